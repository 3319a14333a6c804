//! Following a run folder another process writes: its `config.toml`, the rows `metrics.csv`
//! gains, and `summary.json` and the Q-table once it ends, turned into the same events a
//! worker sends, so the screen draws a watched run as it draws its own.

use std::io::{Read, Seek, SeekFrom};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::{Context, Result};

use crate::agent::QTable;
use crate::config::{self, Overrides, RunConfig, Source};
use crate::io::{MetricsRow, parse_metrics_line};
use crate::train::stats::Chunk;
use crate::train::{Budget, Event, PastWindow, Progress, RunInfo, RunState, StateMap, Summary};

/// Where a followed run stands.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Status {
    /// No `config.toml` yet.
    Waiting,
    Running,
    Done,
}

/// Reads a run folder incrementally: each poll takes only what was appended since the last.
#[derive(Debug)]
pub struct Follower {
    dir: PathBuf,
    config: Option<RunConfig>,
    /// A program's run (`rltui run`) has its `program.json` where a preset's has its config.
    program: Option<crate::external::ProgramFile>,
    /// The program's parameters as the screen was told them (the same `Param`s each time).
    info_params: Vec<crate::param::Param>,
    /// Bytes of `metrics.csv` consumed (whole lines only).
    offset: u64,
    rows: Vec<MetricsRow>,
    summary: Option<Summary>,
    status: Status,
}

impl Follower {
    pub fn new(dir: &Path) -> Follower {
        Follower {
            dir: dir.to_path_buf(),
            config: None,
            program: None,
            info_params: Vec::new(),
            offset: 0,
            rows: Vec::new(),
            summary: None,
            status: Status::Waiting,
        }
    }

    pub fn dir(&self) -> &Path {
        &self.dir
    }

    pub fn status(&self) -> Status {
        self.status
    }

    /// Every row read so far.
    pub fn rows(&self) -> &[MetricsRow] {
        &self.rows
    }

    pub fn summary(&self) -> Option<&Summary> {
        self.summary.as_ref()
    }

    pub fn config(&self) -> Option<&RunConfig> {
        self.config.as_ref()
    }

    /// The mean return of the latest episodes and how many it covers: the run's own last-100
    /// mean once its summary says it; else the last 100 episodes read (windows weighted by their
    /// episodes), or, where the last row alone is wider than 100 episodes, that row's mean
    /// and width (what its 100 episodes were is not in the folder).
    pub fn recent_mean(&self) -> Option<(f64, u64)> {
        if let Some(m) = self
            .summary
            .as_ref()
            .and_then(|s| s.train_mean_return_last100)
        {
            return Some((m, 100));
        }
        let last = self.rows.last()?;
        let before = self
            .rows
            .len()
            .checked_sub(2)
            .map_or(0, |j| self.rows[j].episode);
        let width = last.episode.saturating_sub(before).max(1);
        if width > 100 {
            return Some((last.ret, width));
        }
        self.mean_last100().map(|m| (m, 100))
    }

    /// The mean return of the last 100 episodes read (windows weighted by their episodes).
    pub fn mean_last100(&self) -> Option<f64> {
        let (mut sum, mut n) = (0.0, 0u64);
        for (i, r) in self.rows.iter().enumerate().rev() {
            let before = i.checked_sub(1).map_or(0, |j| self.rows[j].episode);
            let take = r.episode.saturating_sub(before).max(1).min(100 - n);
            sum += r.ret * take as f64;
            n += take;
            if n >= 100 {
                break;
            }
        }
        (n > 0).then(|| sum / n as f64)
    }

    /// What changed since the last poll, as worker events.
    pub fn poll(&mut self) -> Result<Vec<Event>> {
        let mut out = Vec::new();
        if self.status == Status::Done {
            return Ok(out);
        }
        if self.config.is_none() && self.program.is_none() {
            let path = self.dir.join("config.toml");
            if !path.is_file() {
                match self.read_program() {
                    Some((info, view)) => {
                        out.push(Event::Started(Box::new(info)));
                        if let Some(view) = view {
                            out.push(Event::Frames(crate::train::Replay {
                                frames: vec![view],
                                ..Default::default()
                            }));
                        }
                        self.status = Status::Running;
                    }
                    None => return Ok(out),
                }
            }
        }
        if self.config.is_none() && self.program.is_none() {
            let path = self.dir.join("config.toml");
            let config = config::load(Source::File(&path), &Overrides::default())
                .with_context(|| format!("cannot read the run in {}", self.dir.display()))?;
            let (info, frame) = run_info(&config, &self.dir)?;
            out.push(Event::Started(Box::new(info)));
            if let Some(view) = frame {
                out.push(Event::Frames(crate::train::Replay {
                    frames: vec![view],
                    ..Default::default()
                }));
            }
            self.config = Some(config);
            self.status = Status::Running;
        }
        let (before, fresh) = self.read_rows()?;
        if !fresh.is_empty() {
            let mut last = before;
            out.push(Event::History(
                fresh
                    .iter()
                    .map(|r| {
                        let w = PastWindow::from_row(r, last);
                        last = r.episode;
                        w
                    })
                    .collect(),
            ));
        }
        if self.summary.is_none()
            && let Some(summary) = read_summary(&self.dir)
        {
            self.status = Status::Done;
            if let Some(q) = self.read_table() {
                out.push(Event::Snapshot(Arc::new(q)));
            }
            self.summary = Some(summary.clone());
            out.push(Event::Progress(self.progress(RunState::Done)));
            out.push(Event::Finished(Box::new(summary)));
            return Ok(out);
        }
        if !fresh.is_empty() {
            out.push(Event::Progress(self.progress(RunState::Running)));
        }
        Ok(out)
    }

    /// The whole lines appended to `metrics.csv` since the last read, with the episode the
    /// rows before them ended at.
    fn read_rows(&mut self) -> Result<(u64, Vec<MetricsRow>)> {
        let path = self.dir.join("metrics.csv");
        let Ok(mut file) = std::fs::File::open(&path) else {
            return Ok((0, Vec::new()));
        };
        let len = file.metadata().map(|m| m.len()).unwrap_or(0);
        if len < self.offset {
            // Cut back (a resumed run rewinds to its checkpoint): read it again.
            self.offset = 0;
            self.rows.clear();
        }
        file.seek(SeekFrom::Start(self.offset))
            .with_context(|| format!("cannot read {}", path.display()))?;
        let mut text = String::new();
        file.take(len - self.offset)
            .read_to_string(&mut text)
            .with_context(|| format!("cannot read {}", path.display()))?;
        let before = self.rows.last().map_or(0, |r| r.episode);
        let Some(end) = text.rfind('\n') else {
            return Ok((before, Vec::new()));
        };
        let first_read = self.offset == 0;
        self.offset += end as u64 + 1;
        let fresh: Vec<MetricsRow> = text[..end]
            .lines()
            .skip(first_read as usize)
            .filter_map(parse_metrics_line)
            .collect();
        self.rows.extend(fresh.iter().cloned());
        Ok((before, fresh))
    }

    /// A program's run as `program.json` describes it, once the program has said hello.
    fn read_program(&mut self) -> Option<(RunInfo, Option<crate::env::View>)> {
        use crate::external::info;
        let text = std::fs::read_to_string(self.dir.join(info::PROGRAM_FILE)).ok()?;
        let file: crate::external::ProgramFile = serde_json::from_str(&text).ok()?;
        let (spec, env) = info::environment(file.env.as_deref());
        let params: Vec<crate::param::Param> = file
            .params
            .iter()
            .map(|(n, v)| crate::param::ProgramParam::declare(n, *v, None, None, false))
            .collect();
        let view = env.map(|mut e| {
            e.reset(Some(0));
            e.view()
        });
        let run_info = info::run_info(&file, &spec, &params, &self.dir);
        self.program = Some(file);
        self.info_params = params;
        Some((run_info, view))
    }

    fn read_table(&self) -> Option<QTable> {
        let loaded = crate::io::table_file::read(&self.dir.join("qtable.npy")).ok()?;
        let n_actions = *loaded.shape.last()?;
        let n_states = loaded.values.len().checked_div(n_actions)?;
        QTable::from_values(n_states, n_actions, loaded.values)
    }

    fn progress(&self, state: RunState) -> Progress {
        let last = self.rows.last();
        let config = self.config.as_ref();
        let budget = match (&self.program, config) {
            (Some(p), _) => p.episodes.map_or(Budget::None, Budget::Episodes),
            (None, c) => c.map_or(Budget::None, Budget::of),
        };
        let wall = last.map_or(0.0, |r| r.wall_s);
        let steps = last.map_or(0, |r| r.steps);
        let recent = self.recent_mean();
        Progress {
            episodes: last.map_or(0, |r| r.episode),
            steps,
            chunk: Chunk::default(),
            epsilon: last.map_or(0.0, |r| r.epsilon),
            alpha: last.map_or(0.0, |r| r.alpha),
            gamma: match &self.program {
                Some(_) => self
                    .program_values()
                    .iter()
                    .find(|(p, _)| matches!(p.name(), "gamma" | "discount"))
                    .map_or(0.0, |(_, v)| *v),
                None => config.map_or(0.0, |c| c.agent.gamma),
            },
            mean_last100: recent.map(|m| m.0),
            mean_over: recent.map_or(100, |m| m.1),
            steps_per_s: if wall > 0.0 { steps as f64 / wall } else { 0.0 },
            loss: last.and_then(|r| r.loss),
            wall_s: wall,
            // The folder has wall time only: training's own time is not recorded there.
            train_s: wall,
            running_s: wall,
            pace: crate::train::Pace::Max,
            curve: None,
            last_return: last.map(|r| r.ret),
            state,
            budget,
            own: self.program_values(),
        }
    }

    /// A program's parameters as the folder last says them: the summary's values once it
    /// has ended, else the ones it declared (changes by key are in events.csv).
    fn program_values(&self) -> Vec<(crate::param::Param, f64)> {
        let Some(file) = &self.program else {
            return Vec::new();
        };
        let last = self.summary.as_ref().and_then(|s| s.program.as_ref());
        let params = self.info_params.iter();
        params
            .zip(&file.params)
            .map(|(p, (name, v))| {
                (
                    *p,
                    last.and_then(|l| l.params.get(name)).copied().unwrap_or(*v),
                )
            })
            .collect()
    }
}

fn read_summary(dir: &Path) -> Option<Summary> {
    let text = std::fs::read_to_string(dir.join("summary.json")).ok()?;
    serde_json::from_str(&text).ok()
}

/// What the screen needs to know of a run from its configuration, and the environment's first
/// frame (the grid worlds' heatmap is drawn on their map).
fn run_info(config: &RunConfig, dir: &Path) -> Result<(RunInfo, Option<crate::env::View>)> {
    let mut env = config.make_eval_env()?;
    let spec = env.spec().clone();
    env.reset(Some(config.train.seed));
    let view = env.view();
    let kind = config.agent.kind;
    let (shape, centres) = if kind.is_model() {
        (Vec::new(), Vec::new())
    } else {
        let map = StateMap::for_run(config, &spec)?;
        let centres = map
            .discretizer()
            .map(|d| (0..d.dims()).map(|i| d.centres(i)).collect())
            .unwrap_or_default();
        (map.shape(), centres)
    };
    let (heat_title, heat_value) = crate::train::panel::heat_labels(kind);
    let info = RunInfo {
        name: config.name(),
        agent: kind.title().to_string(),
        spec,
        shape,
        centres,
        budget: Budget::of(config),
        run_dir: dir.to_path_buf(),
        seed: config.train.seed,
        lingers: false,
        params: crate::train::panel::panel_params(config),
        heat_title,
        heat_value,
        q_start: crate::train::panel::q_start(config),
        program: None,
    };
    Ok((info, Some(view)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Write;

    fn kinds(events: &[Event]) -> Vec<&'static str> {
        events
            .iter()
            .map(|e| match e {
                Event::Started(_) => "started",
                Event::Frames(_) => "frames",
                Event::History(_) => "history",
                Event::Progress(_) => "progress",
                Event::Snapshot(_) => "snapshot",
                Event::Finished(_) => "finished",
                _ => "other",
            })
            .collect()
    }

    #[test]
    fn a_programs_folder_is_followed_through_its_program_json() {
        let dir = std::env::temp_dir().join(format!("rltui-follow-program-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let file = crate::external::ProgramFile {
            command: vec!["python".into(), "taxi_q.py".into()],
            name: "taxi-tutorial".into(),
            env: Some("Taxi-v4".into()),
            env_known: true,
            params: vec![("alpha".into(), 0.1), ("gamma".into(), 0.6)],
            episodes: Some(10),
            table_shape: vec![500, 6],
            metrics: vec![],
            client: String::new(),
        };
        std::fs::write(
            dir.join("program.json"),
            serde_json::to_string(&file).unwrap(),
        )
        .unwrap();
        let mut f = Follower::new(&dir);
        assert!(f.poll().unwrap().is_empty() || f.status() == Status::Running);
        let mut m = std::fs::File::create(dir.join("metrics.csv")).unwrap();
        writeln!(m, "{}", crate::io::METRICS_HEADER).unwrap();
        writeln!(m, "1,200,-200,-200,-200,200,0,0.1,0.1,,,,,0.5,,").unwrap();
        writeln!(m, "2,213,7,7,7,13,0,0.1,0.1,,,,,0.6,,").unwrap();
        let mut f = Follower::new(&dir);
        let events = f.poll().unwrap();
        assert_eq!(kinds(&events), ["started", "frames", "history", "progress"]);
        let Event::Started(info) = &events[0] else {
            unreachable!()
        };
        assert_eq!(info.program.as_deref(), Some("python taxi_q.py"));
        assert_eq!(
            (info.name.as_str(), info.shape.as_slice()),
            ("taxi-tutorial", &[500][..])
        );
        let Event::Progress(p) = &events[3] else {
            unreachable!()
        };
        assert_eq!(
            (p.episodes, p.budget, p.gamma),
            (2, Budget::Episodes(10), 0.6)
        );
        // Once it has ended, the summary's last values are the panel's.
        let mut summary = serde_json::json!({
            "preset": null, "env": "Taxi-v4", "agent": "python taxi_q.py", "seed": 0,
            "episodes": 2, "steps": 213, "wall_s": 0.6, "steps_per_s": 355.0,
            "train_mean_return_last100": -96.5, "stopped": "exited", "eval": null,
            "run_dir": dir.display().to_string(),
        });
        summary["program"] = serde_json::json!({
            "command": ["python", "taxi_q.py"], "exit_code": 0, "ended": "exited with status 0",
            "connected": true, "params": {"alpha": 0.125, "gamma": 0.6}, "problems": [],
        });
        std::fs::write(dir.join("summary.json"), summary.to_string()).unwrap();
        let events = f.poll().unwrap();
        let Some(Event::Progress(p)) = events.iter().find(|e| matches!(e, Event::Progress(_)))
        else {
            panic!("{:?}", kinds(&events))
        };
        assert_eq!(
            p.own.iter().map(|(_, v)| *v).collect::<Vec<_>>(),
            [0.125, 0.6]
        );
        assert_eq!(f.status(), Status::Done);
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_growing_folder_is_read_line_by_line_and_a_torn_line_waits() {
        let dir = std::env::temp_dir().join(format!("rltui-follow-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let mut f = Follower::new(&dir);
        assert!(f.poll().unwrap().is_empty(), "nothing to follow yet");
        assert_eq!(f.status(), Status::Waiting);
        let config = config::load(Source::Preset("taxi_q"), &Overrides::default()).unwrap();
        std::fs::write(dir.join("config.toml"), config.to_toml()).unwrap();
        let mut metrics = std::fs::File::create(dir.join("metrics.csv")).unwrap();
        write!(
            metrics,
            "{}\n1,200,-200.0,-200.0,-200.0,200.0,0.0,0.1,0.1,,,,,0.01\n2,220,-2.0,-2.0,-2.0,20.0,1.0,0.1,0.1,,,,,0.02\n3,23",
            crate::io::METRICS_HEADER
        )
        .unwrap();
        metrics.flush().unwrap();
        let first = f.poll().unwrap();
        assert_eq!(kinds(&first), ["started", "frames", "history", "progress"]);
        assert_eq!(f.rows().len(), 2, "the torn third line waits");
        let Event::Progress(p) = &first[3] else {
            unreachable!()
        };
        assert_eq!((p.episodes, p.steps, p.state), (2, 220, RunState::Running));
        assert_eq!(f.mean_last100(), Some(-101.0));
        assert!(f.poll().unwrap().is_empty(), "nothing new");
        writeln!(metrics, "5,-1.0,-1.0,-1.0,15.0,1.0,0.1,0.1,,,,,0.03").unwrap();
        metrics.flush().unwrap();
        let next = f.poll().unwrap();
        assert_eq!(kinds(&next), ["history", "progress"]);
        let Event::History(w) = &next[0] else {
            unreachable!()
        };
        assert_eq!((w[0].episode, w[0].chunk.episodes), (3, 1));
        assert_eq!(f.rows()[2].steps, 235);
        std::fs::write(
            dir.join("summary.json"),
            r#"{"preset":"taxi_q","env":"Taxi-v3","agent":"q_learning","seed":0,"episodes":3,"steps":235,"wall_s":0.03,"steps_per_s":7833.0,"train_mean_return_last100":-67.67,"stopped":"budget","eval":null,"run_dir":"x"}"#,
        )
        .unwrap();
        let end = f.poll().unwrap();
        assert_eq!(kinds(&end), ["progress", "finished"]);
        assert_eq!(f.status(), Status::Done);
        assert!(f.poll().unwrap().is_empty());
        let _ = std::fs::remove_dir_all(&dir);
    }
}
