//! What each message of the program does: the hello sets the run up, an episode is a row,
//! an ack a change recorded at its episode, a table a snapshot or a save.

use super::*;

/// An episode length past this is no program's (a counter that wrapped, or a lie).
const MAX_BELIEVABLE_LEN: u64 = 1 << 40;
/// Unasked tables go to the screen at most this often.
const SNAPSHOT_PERIOD: Duration = Duration::from_millis(200);

impl Bridge {
    /// An episode came while the run was paused: the program does not pause (it ignores the
    /// message, or calls no `episode()` that would block). Its time counts as running from
    /// the pause to this episode, and the status line says so once.
    fn went_on_while_paused(&mut self) {
        let Some(since) = self.paused_since else {
            return;
        };
        // Episodes already on their way when the pause was sent are no sign.
        if since.elapsed() < Duration::from_millis(500) {
            return;
        }
        self.paused_since = Some(Instant::now());
        if !self.ignores_pause {
            self.ignores_pause = true;
            self.problem(
                "the program went on while paused (it does not pause: mon.episode() blocks while paused); its time counts as running"
                    .into(),
            );
        }
    }

    pub(super) fn inbound(&mut self, m: Inbound) -> Result<()> {
        match m {
            Inbound::Stranger(why) => self.problem(format!(
                "{why} tried to reach rltui's socket; it was refused unread"
            )),
            Inbound::Opened(id, stream) => match self.conns.chosen {
                None => self.choose(id, stream),
                Some(_) => self.refuse_second(stream),
            },
            Inbound::Read(id, r) => {
                if matches!(r, Read1::Message(ref m) if matches!(**m, Incoming::Table { .. })) {
                    // The reader may read its next table now.
                    let _ = self.conns.table_slots.try_recv();
                }
                if self.conns.chosen == Some(id) {
                    return self.read(r);
                }
                // The inherited pair closed unused (the program connected through the path,
                // or not at all), or a refused connection's last words.
                if r == Read1::End {
                    return Ok(());
                }
                // A connection that speaks first is the program's; one after it is refused.
                let Some(at) = self.conns.waiting.iter().position(|(w, _)| *w == id) else {
                    return Ok(());
                };
                let (_, stream) = self.conns.waiting.remove(at);
                if self.conns.chosen.is_some() {
                    self.refuse_second(stream);
                    return Ok(());
                }
                self.choose(id, stream);
                self.read(r)?;
            }
        }
        Ok(())
    }

    /// A connection after the program's: told why, closed, and said.
    fn refuse_second(&mut self, stream: UnixStream) {
        self.refuse(
            stream,
            "rltui takes one connection per run and has one already",
        );
        self.problem(
            "the program opened a second connection to rltui; it was refused (one Monitor per run)"
                .into(),
        );
    }

    /// Connection `id` speaks for the program from now on.
    fn choose(&mut self, id: u32, stream: UnixStream) {
        let _ = stream.set_write_timeout(Some(WRITE_TIMEOUT));
        self.conns.chosen = Some(id);
        self.writer = Some(stream);
        self.connected = true;
    }

    /// An `error` line naming the rule, then both halves shut: the other end reads the
    /// reason, then the end of the connection.
    pub(super) fn refuse(&mut self, mut stream: UnixStream, why: &str) {
        let _ = stream.set_write_timeout(Some(Duration::from_millis(200)));
        let _ = stream.write_all(Outgoing::Error(why.into()).line().as_bytes());
        let _ = stream.shutdown(std::net::Shutdown::Both);
    }

    /// Ends the chosen connection after telling the program why.
    fn refuse_chosen(&mut self, why: &str) {
        if let Some(w) = self.writer.take() {
            self.refuse(w, why);
        }
        self.closed = true;
    }

    fn read(&mut self, r: Read1) -> Result<()> {
        match r {
            Read1::End => {
                self.closed = true;
                self.writer = None;
            }
            Read1::Fault(f) => {
                let refused_hello = self.hello.is_none()
                    && matches!(f, Fault::BadHello(_) | Fault::Garbage(_) | Fault::TooLong);
                if refused_hello {
                    let why = match &f {
                        Fault::BadHello(w) => format!("the hello was refused: {w}"),
                        Fault::Garbage(w) => format!(
                            "the first message must be a hello, one JSON object on one line: {w}"
                        ),
                        other => other.to_string(),
                    };
                    self.refuse_chosen(&why);
                    self.problem(format!("{why}; the connection was closed"));
                    return Ok(());
                }
                if matches!(f, Fault::CutShort(_) | Fault::TooBig(_)) {
                    self.closed = true;
                    self.writer = None;
                }
                self.problem(f.to_string());
            }
            Read1::Message(m) => self.message(*m)?,
        }
        Ok(())
    }

    pub(super) fn message(&mut self, m: Incoming) -> Result<()> {
        if self.hello.is_none() && !matches!(m, Incoming::Hello(_) | Incoming::Bye) {
            self.problem("the program sent a message before its hello; it was skipped".into());
            return Ok(());
        }
        match m {
            Incoming::Hello(h) => self.on_hello(h)?,
            Incoming::Episode {
                ret,
                len,
                metrics,
                params,
            } => self.on_episode(ret, len, &metrics, &params)?,
            Incoming::Ack { id, value, .. } => self.on_ack(id, value)?,
            Incoming::Step {
                obs, ret, t, done, ..
            } => {
                if let Some(env) = self.env.as_mut()
                    && self.opts.screen
                    && let Some(view) = info::view_of(env.as_mut(), &obs)
                {
                    let _ = self.events.try_send(Event::Live(LiveStep {
                        view,
                        episode: self.tally.episodes + 1,
                        step: t.unwrap_or(0),
                        epsilon: self.tally.epsilon,
                        explored: None,
                        ret: ret.unwrap_or(0.0),
                        done,
                    }));
                }
            }
            Incoming::Table { shape, why, values } => self.on_table(shape, why, values)?,
            Incoming::Bye => {
                self.closed = true;
            }
        }
        Ok(())
    }

    pub(super) fn on_hello(&mut self, h: Hello) -> Result<()> {
        if self.hello.is_some() {
            self.problem("the program said hello twice; the second was skipped".into());
            return Ok(());
        }
        if h.protocol != u64::from(PROTOCOL) {
            self.refuse_chosen(&format!(
                "this rltui speaks protocol {PROTOCOL}, the program {}: install the rltui package that came with it (pip install ./python)",
                h.protocol
            ));
            self.problem(format!(
                "the program speaks protocol {}, this rltui {PROTOCOL}; install the Python package of this rltui (pip install ./python)",
                h.protocol
            ));
            return Ok(());
        }
        let (spec, env) = info::environment(h.env.as_deref());
        if h.env.is_some() && env.is_none() {
            self.log(format!(
                "rltui does not know the environment {}; the run goes on without its view",
                h.env.as_deref().unwrap_or_default()
            ));
        }
        self.spec = spec;
        self.env = env;
        if let Some(env) = self.env.as_mut() {
            // The map (or the cart) before the first frame comes.
            env.reset(Some(0));
            let view = env.view();
            let _ = self.events.try_send(Event::Frames(crate::train::Replay {
                frames: vec![view],
                ..Default::default()
            }));
        }
        self.params = info::params(&h);
        self.values = h.params.iter().map(|d| d.value).collect();
        self.file.env = h.env.clone();
        self.file.env_known = self.env.is_some();
        self.file.params = self.named_values();
        self.file.episodes = h.episodes;
        self.file.metrics = h.metrics.clone();
        self.file.client = h.client.clone();
        if let Some(n) = &h.name {
            self.file.name = n.clone();
        }
        self.hello = Some(h);
        self.write_program_file()?;
        if self.opts.tensorboard {
            let text = serde_json::to_string_pretty(&self.file)?;
            self.run.open_tensorboard(&text)?;
        }
        // Changes planned on the command line travel with the welcome: the program applies
        // each at the end of its episode, exactly, as a preset's `train.changes` are.
        let mut planned = Vec::new();
        for c in std::mem::take(&mut self.planned) {
            let Some(index) = self.params.iter().position(|p| p.name() == c.name) else {
                self.problem(format!(
                    "--change names {}, which the program did not declare",
                    c.name
                ));
                continue;
            };
            let (lo, hi) = self.params[index].range();
            if !(lo..=hi).contains(&c.value) {
                self.problem(format!(
                    "--change {}:{}={} is outside {}'s range [{lo}, {hi}]; it was not sent",
                    c.episode, c.name, c.value, c.name
                ));
                continue;
            }
            let (id, value) = self.pending_change(index, c.value);
            planned.push(crate::external::wire::Planned {
                id,
                episode: c.episode,
                name: c.name,
                value,
            });
        }
        self.send(&Outgoing::Welcome {
            paused: self.paused,
            pace: self.pace,
            frames_per_s: if self.opts.screen { FRAMES_PER_S } else { 0.0 },
            planned,
        });
        self.started_event();
        Ok(())
    }

    pub(super) fn write_program_file(&self) -> Result<()> {
        let mut text = serde_json::to_string_pretty(&self.file)?;
        text.push('\n');
        crate::io::write_atomic(&self.run.path().join(info::PROGRAM_FILE), text.as_bytes())
    }

    pub(super) fn on_episode(
        &mut self,
        ret: Option<f64>,
        len: u64,
        metrics: &[(String, Option<f64>)],
        params: &[(String, f64)],
    ) -> Result<()> {
        let n = self.tally.episodes + 1;
        let ret = match ret {
            Some(r) if r.is_finite() => r,
            other => {
                self.problem(format!(
                    "episode {n}'s return is not a number ({}); its row says NaN",
                    other.map_or("null".into(), |r| r.to_string())
                ));
                f64::NAN
            }
        };
        for (k, v) in params {
            if let Some(i) = self.params.iter().position(|p| p.name() == k) {
                self.values[i] = *v;
            }
        }
        if self.paused && !self.stepping {
            self.went_on_while_paused();
        }
        if len > MAX_BELIEVABLE_LEN {
            self.problem(format!(
                "episode {n} says it took {len} steps; the step count stops at its largest value rather than wrap"
            ));
        }
        // The first episode fixes the metric columns: program.json says them from then on.
        let first = self.tally.columns.is_none();
        let wall = self.started.elapsed().as_secs_f64();
        let values = self.named_values();
        let fresh = record::episode(
            &mut self.run,
            &mut self.tally,
            &self.file.metrics,
            ret,
            len,
            metrics,
            &values,
            wall,
        )?;
        if first {
            self.file.metrics = self.tally.columns.clone().unwrap_or_default();
            self.write_program_file()?;
        }
        for k in fresh {
            self.problem(format!(
                "the metric {k} first came after episode 1, so metrics.csv has no column for it (declare it: Monitor(metrics=[\"{k}\"]))"
            ));
        }
        if self.stepping {
            self.stepping = false;
            self.set_paused(true);
        }
        self.progress(false);
        Ok(())
    }

    pub(super) fn on_ack(&mut self, id: u64, value: f64) -> Result<()> {
        let Some(at) = self.pending.iter().position(|p| p.id == id) else {
            self.problem(format!(
                "the program acknowledged change {id}, which rltui never sent"
            ));
            return Ok(());
        };
        let p = self.pending.remove(at);
        self.values[p.index] = value;
        let name = self.params[p.index].name();
        let (old, new) = (p.old.to_string(), value.to_string());
        self.record(EventKind::Set, name, &old, &new)?;
        let _ = self.events.try_send(Event::Applied(Change {
            episode: self.tally.episodes,
            steps: self.tally.steps,
            kind: EventKind::Set,
            key: name.to_string(),
            old,
            new,
        }));
        self.progress(true);
        Ok(())
    }

    pub(super) fn on_table(
        &mut self,
        shape: Vec<usize>,
        why: TableWhy,
        values: Vec<f64>,
    ) -> Result<()> {
        if let Some((known, _, _)) = &self.table
            && *known != shape
        {
            self.problem(format!(
                "the program's table changed shape from {known:?} to {shape:?}; rltui keeps the first shape, so it was skipped"
            ));
            return Ok(());
        }
        let Some(q) = record::as_qtable(&shape, values) else {
            return Ok(());
        };
        if self.table.is_none() {
            if let Some(n) = self.spec.n_states().filter(|&n| n > 0 && n != q.n_states()) {
                self.problem(format!(
                    "the program's table has {} rows of states, {} has {n}; it was skipped",
                    q.n_states(),
                    self.spec.id
                ));
                return Ok(());
            }
            self.file.table_shape = shape.clone();
            self.write_program_file()?;
            if self.opts.screen {
                // The heatmap learns the table's shape.
                self.started_event();
            }
        }
        let q = Arc::new(q);
        let saving = why == TableWhy::Save || self.asked == Some(TableWhy::Save);
        let asked = self.asked.take().is_some();
        self.table = Some((shape.clone(), q.clone(), why == TableWhy::Final));
        // Tables the screen asked for are drawn; unasked ones a few times a second at most,
        // so a flood never queues tables on their way to the screen.
        let due = self
            .last_snapshot
            .is_none_or(|t| t.elapsed() >= SNAPSHOT_PERIOD);
        if asked || due || why == TableWhy::Final {
            self.last_snapshot = Some(Instant::now());
            let _ = self.events.try_send(Event::Snapshot(q.clone()));
        }
        if saving {
            let path =
                record::write_table(self.run.path(), "qtable.npy", Format::Npy, &shape, &q, None)?;
            self.record(EventKind::Save, "qtable", "", "qtable.npy")?;
            let _ = self.events.try_send(Event::Saved(path));
        }
        for format in std::mem::take(&mut self.exports) {
            let name = format!("qtable-ep{}.{}", self.tally.episodes, format.extension());
            let spec = self.env.as_ref().map(|_| &self.spec);
            match record::write_table(self.run.path(), &name, format, &shape, &q, spec) {
                Ok(path) => {
                    self.record(EventKind::Export, "qtable", "", &name)?;
                    self.log(format!("exported {}", path.display()));
                }
                Err(e) => self.log(format!("{e:#}")),
            }
        }
        Ok(())
    }
}
