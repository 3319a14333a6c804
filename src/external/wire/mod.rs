//! The wire format between rltui and a program of the user's (docs/protocol.md): one JSON
//! object per line over a Unix socket, each line at most [`MAX_LINE`] bytes, a table's values
//! as raw little-endian bytes right after its header line.
//!
//! Why JSON lines: a loop in any language can speak it with its standard library, and a
//! person can read it with `socat`. Why raw bytes for tables: a 500x6 Q-table is 24 KB of
//! doubles, and printing then parsing 3,000 decimals a few times a second would cost the
//! program more than its own loop.

use std::io::{BufRead, ErrorKind, Read};

use serde::Deserialize;
use serde_json::Value;

/// The protocol version this rltui speaks (the hello's `protocol`).
pub const PROTOCOL: u32 = 1;
/// The longest line either side may send, newline included.
pub const MAX_LINE: usize = 64 * 1024;
/// The largest table's bytes (16 M doubles, 128 MiB, would be a table no screen can show; this
/// is 8 M doubles).
pub const MAX_TABLE_BYTES: u64 = 64 * 1024 * 1024;
/// Parameters a program may declare, and program metrics per episode.
pub const MAX_PARAMS: usize = 16;
pub const MAX_METRICS: usize = 32;
/// The longest name of a parameter or metric.
pub const MAX_NAME: usize = 40;

/// A parameter the program lets the keys change: its value and, optionally, its range.
#[derive(Clone, Debug, PartialEq)]
pub struct ParamDecl {
    pub name: String,
    pub value: f64,
    pub min: Option<f64>,
    pub max: Option<f64>,
    /// A count: whole values only.
    pub whole: bool,
}

/// The first message: who the program is and what it declares.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Hello {
    pub protocol: u64,
    pub client: String,
    pub env: Option<String>,
    pub name: Option<String>,
    pub params: Vec<ParamDecl>,
    /// The episodes the program means to run, when it knows (a progress bar).
    pub episodes: Option<u64>,
    /// The metric columns it will report (more may be found in its first episode).
    pub metrics: Vec<String>,
    pub seed: Option<u64>,
}

/// What a program sends.
#[derive(Clone, Debug, PartialEq)]
pub enum Incoming {
    Hello(Hello),
    /// An episode ended: its return (None: not a number), length, the program's metrics, and
    /// the current values of its parameters.
    Episode {
        ret: Option<f64>,
        len: u64,
        metrics: Vec<(String, Option<f64>)>,
        params: Vec<(String, f64)>,
    },
    /// A change rltui sent has been applied by the program.
    Ack {
        id: u64,
        name: String,
        value: f64,
    },
    /// One step of the episode in progress, for the environment panel.
    Step {
        obs: Value,
        action: Option<i64>,
        reward: Option<f64>,
        ret: Option<f64>,
        t: Option<u64>,
        done: bool,
    },
    /// The registered table: its shape (the last axis the actions), why it was sent, and its
    /// values as doubles.
    Table {
        shape: Vec<usize>,
        why: TableWhy,
        values: Vec<f64>,
    },
    /// The program is done with rltui.
    Bye,
}

/// Why a program sent its table.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TableWhy {
    /// The screen asked for one to draw.
    Snapshot,
    /// `s` asked to save it.
    Save,
    /// The program's last, sent as it closes.
    Final,
}

/// What went wrong with what the program sent: said on the status line and kept in the
/// summary. Each names the fault and what the program should do.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Fault {
    /// A line that is no JSON object of a known type (skipped; the stream goes on).
    Garbage(String),
    /// A hello rltui refuses, and the rule it breaks: answered with `error`, and the
    /// connection closed.
    BadHello(String),
    /// A line past [`MAX_LINE`] (skipped up to its end).
    TooLong,
    /// A table whose header is wrong, or larger than [`MAX_TABLE_BYTES`].
    BadTable(String),
    /// A table past [`MAX_TABLE_BYTES`]: its bytes cannot be skipped safely, so reading ends.
    TooBig(u64),
    /// The connection ended inside a message.
    CutShort(usize),
}

impl std::fmt::Display for Fault {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Fault::Garbage(why) => write!(
                f,
                "the program sent a message rltui cannot read ({why}); it was skipped"
            ),
            Fault::BadHello(why) => write!(
                f,
                "the program's hello was refused: {why}; its connection was closed"
            ),
            Fault::TooLong => write!(
                f,
                "the program sent a message over {} KiB; it was skipped (send tables with mon.table)",
                MAX_LINE / 1024
            ),
            Fault::BadTable(why) => write!(f, "the program sent a table rltui cannot use: {why}"),
            Fault::TooBig(n) => write!(
                f,
                "the program sent a table of {n} bytes, more than the {} MiB rltui takes; its connection was closed",
                MAX_TABLE_BYTES >> 20
            ),
            Fault::CutShort(n) => write!(
                f,
                "the program's connection ended in the middle of a message ({n} bytes of it came)"
            ),
        }
    }
}

/// One read from the connection: a message, a fault to report (reading goes on), or the end.
#[derive(Debug, PartialEq)]
pub enum Read1 {
    Message(Box<Incoming>),
    Fault(Fault),
    End,
}

/// Reads messages off a byte stream with every length bounded.
pub struct Reader<R: BufRead> {
    inner: R,
    line: Vec<u8>,
    /// Called before a table's bytes are read: it waits while the tables read before are
    /// still on their way, so a flood of tables costs one table's memory, not a queue's.
    table_gate: Option<Box<dyn FnMut() + Send>>,
}

impl<R: BufRead> Reader<R> {
    pub fn new(inner: R) -> Reader<R> {
        Reader {
            inner,
            line: Vec::with_capacity(256),
            table_gate: None,
        }
    }

    /// A reader whose tables wait for `gate` first.
    pub fn with_table_gate(inner: R, gate: impl FnMut() + Send + 'static) -> Reader<R> {
        Reader {
            table_gate: Some(Box::new(gate)),
            ..Reader::new(inner)
        }
    }

    /// The next message, fault or end.
    pub fn read(&mut self) -> Read1 {
        match self.read_line() {
            Ok(Some(())) => {}
            Ok(None) => return Read1::End,
            Err(fault) => return Read1::Fault(fault),
        }
        match parse(&self.line) {
            Ok(Parsed::Message(m)) => Read1::Message(Box::new(m)),
            Ok(Parsed::TableHeader {
                shape,
                why,
                dtype,
                nbytes,
            }) => self.read_table(shape, why, dtype, nbytes),
            Ok(Parsed::BadTable { fault, skip }) => {
                // Its bytes follow all the same: passed over, so the next line is a line.
                let skipped =
                    std::io::copy(&mut (&mut self.inner).take(skip), &mut std::io::sink());
                match skipped {
                    Ok(n) if n == skip => Read1::Fault(fault),
                    Ok(n) => Read1::Fault(Fault::CutShort(n as usize)),
                    Err(_) => Read1::Fault(Fault::CutShort(0)),
                }
            }
            Err(f) => Read1::Fault(f),
        }
    }

    /// One line into `self.line` (without its newline); `None` at a clean end.
    fn read_line(&mut self) -> Result<Option<()>, Fault> {
        self.line.clear();
        let mut too_long = false;
        loop {
            let buf = match self.inner.fill_buf() {
                Ok(b) => b,
                Err(e) if e.kind() == ErrorKind::Interrupted => continue,
                Err(_) => &[],
            };
            if buf.is_empty() {
                return match (self.line.len(), too_long) {
                    (0, false) => Ok(None),
                    (n, _) => Err(Fault::CutShort(n)),
                };
            }
            let (take, done) = match buf.iter().position(|&b| b == b'\n') {
                Some(i) => (i + 1, true),
                None => (buf.len(), false),
            };
            if !too_long {
                let chunk = if done { &buf[..take - 1] } else { &buf[..take] };
                if self.line.len() + chunk.len() >= MAX_LINE {
                    too_long = true;
                    self.line.clear();
                } else {
                    self.line.extend_from_slice(chunk);
                }
            }
            self.inner.consume(take);
            if done {
                return if too_long {
                    Err(Fault::TooLong)
                } else {
                    Ok(Some(()))
                };
            }
        }
    }

    fn read_table(&mut self, shape: Vec<usize>, why: TableWhy, dtype: Dtype, nbytes: u64) -> Read1 {
        if let Some(gate) = self.table_gate.as_mut() {
            gate();
        }
        let item = if dtype == Dtype::F8 { 8 } else { 4 };
        let mut values: Vec<f64> = Vec::with_capacity((nbytes / item) as usize);
        // Read and converted a piece at a time: a float32 table never sits in memory twice.
        let mut piece = vec![0u8; (1 << 16) * item as usize];
        let mut got = 0usize;
        while (got as u64) < nbytes {
            let want = piece.len().min((nbytes - got as u64) as usize);
            if self.inner.read_exact(&mut piece[..want]).is_err() {
                return Read1::Fault(Fault::CutShort(got));
            }
            got += want;
            match dtype {
                Dtype::F8 => values.extend(
                    piece[..want]
                        .chunks_exact(8)
                        .map(|c| f64::from_le_bytes(c.try_into().unwrap_or([0; 8]))),
                ),
                Dtype::F4 => values.extend(
                    piece[..want]
                        .chunks_exact(4)
                        .map(|c| f32::from_le_bytes(c.try_into().unwrap_or([0; 4])) as f64),
                ),
            }
        }
        Read1::Message(Box::new(Incoming::Table { shape, why, values }))
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Dtype {
    F8,
    F4,
}

enum Parsed {
    Message(Incoming),
    TableHeader {
        shape: Vec<usize>,
        why: TableWhy,
        dtype: Dtype,
        nbytes: u64,
    },
    /// A table header rltui refuses, whose `skip` bytes follow it.
    BadTable {
        fault: Fault,
        skip: u64,
    },
}

#[derive(Deserialize)]
struct RawParam {
    name: String,
    value: f64,
    #[serde(default)]
    min: Option<f64>,
    #[serde(default)]
    max: Option<f64>,
    #[serde(default)]
    int: bool,
}

fn garbage(why: impl Into<String>) -> Fault {
    Fault::Garbage(why.into())
}

fn bad_hello(why: impl Into<String>) -> Fault {
    Fault::BadHello(why.into())
}

/// A name as rltui keeps it: short, printable, one CSV cell without quoting.
fn name_ok(name: &str) -> bool {
    !name.is_empty()
        && name.len() <= MAX_NAME
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.' | '/'))
}

fn parse(line: &[u8]) -> Result<Parsed, Fault> {
    let text = std::str::from_utf8(line).map_err(|_| garbage("not UTF-8"))?;
    if text.starts_with('\u{feff}') {
        return Err(garbage(
            "it starts with a byte-order mark; send UTF-8 without one",
        ));
    }
    let v: Value =
        serde_json::from_str(text.trim()).map_err(|e| garbage(format!("not JSON: {e}")))?;
    let Value::Object(o) = v else {
        return Err(garbage("not a JSON object"));
    };
    let kind = o
        .get("t")
        .and_then(Value::as_str)
        .ok_or_else(|| garbage("no \"t\" field"))?;
    let num = |k: &str| o.get(k).and_then(Value::as_f64);
    let text_of = |k: &str| o.get(k).and_then(Value::as_str).map(str::to_string);
    Ok(Parsed::Message(match kind {
        "hello" => {
            // As sent, never cut to 32 bits: 4294967297 is not protocol 1.
            let protocol = o
                .get("protocol")
                .and_then(Value::as_u64)
                .ok_or_else(|| bad_hello("a hello without its protocol number"))?;
            let raw: Vec<RawParam> = match o.get("params") {
                None | Some(Value::Null) => Vec::new(),
                Some(p) => serde_json::from_value(p.clone())
                    .map_err(|e| bad_hello(format!("the hello's params: {e}")))?,
            };
            if raw.len() > MAX_PARAMS {
                return Err(bad_hello(format!(
                    "{} params declared, at most {MAX_PARAMS}",
                    raw.len()
                )));
            }
            let mut params: Vec<ParamDecl> = Vec::new();
            for p in raw {
                if !name_ok(&p.name) {
                    return Err(bad_hello(format!(
                        "the parameter name {:?} (letters, digits and _-./, at most {MAX_NAME})",
                        p.name
                    )));
                }
                if params.iter().any(|q| q.name == p.name) {
                    return Err(bad_hello(format!(
                        "the parameter {} is declared twice",
                        p.name
                    )));
                }
                if !p.value.is_finite()
                    || p.min.is_some_and(|m| !m.is_finite())
                    || p.max.is_some_and(|m| !m.is_finite())
                {
                    return Err(bad_hello(format!(
                        "the parameter {} is not a finite number",
                        p.name
                    )));
                }
                params.push(ParamDecl {
                    name: p.name,
                    value: p.value,
                    min: p.min,
                    max: p.max,
                    whole: p.int,
                });
            }
            let metrics: Vec<String> = o
                .get("metrics")
                .and_then(Value::as_array)
                .map(|a| {
                    a.iter()
                        .filter_map(Value::as_str)
                        .filter(|n| name_ok(n))
                        .take(MAX_METRICS)
                        .map(str::to_string)
                        .collect()
                })
                .unwrap_or_default();
            Incoming::Hello(Hello {
                protocol,
                client: text_of("client")
                    .unwrap_or_default()
                    .chars()
                    .take(80)
                    .collect(),
                env: text_of("env")
                    .filter(|e| !e.is_empty())
                    .map(|e| e.chars().take(80).collect()),
                name: text_of("name")
                    .filter(|n| !n.is_empty())
                    .map(|n| n.chars().take(80).collect()),
                params,
                episodes: o.get("episodes").and_then(Value::as_u64),
                metrics,
                seed: o.get("seed").and_then(Value::as_u64),
            })
        }
        "episode" => {
            let ret = match o.get("ret") {
                Some(Value::Number(n)) => n.as_f64(),
                Some(Value::Null) => None,
                _ => return Err(garbage("an episode without its return (\"ret\")")),
            };
            let len = o.get("len").and_then(Value::as_u64).unwrap_or(0);
            let metrics = match o.get("metrics") {
                Some(Value::Object(m)) => {
                    if m.len() > MAX_METRICS {
                        return Err(garbage(format!(
                            "{} metrics in one episode, at most {MAX_METRICS}",
                            m.len()
                        )));
                    }
                    m.iter()
                        .filter(|(k, _)| name_ok(k))
                        .map(|(k, v)| (k.clone(), v.as_f64()))
                        .collect()
                }
                _ => Vec::new(),
            };
            let params = match o.get("params") {
                Some(Value::Object(m)) => m
                    .iter()
                    .take(MAX_PARAMS)
                    .filter_map(|(k, v)| Some((k.clone(), v.as_f64().filter(|x| x.is_finite())?)))
                    .collect(),
                _ => Vec::new(),
            };
            Incoming::Episode {
                ret,
                len,
                metrics,
                params,
            }
        }
        "ack" => Incoming::Ack {
            id: o
                .get("id")
                .and_then(Value::as_u64)
                .ok_or_else(|| garbage("an ack without its id"))?,
            name: text_of("name").unwrap_or_default(),
            value: num("value").ok_or_else(|| garbage("an ack without its value"))?,
        },
        "step" => Incoming::Step {
            obs: o.get("obs").cloned().unwrap_or(Value::Null),
            action: o.get("action").and_then(Value::as_i64),
            reward: num("reward"),
            ret: num("ret"),
            t: o.get("k").and_then(Value::as_u64),
            done: o.get("done").and_then(Value::as_bool).unwrap_or(false),
        },
        "table" => return table_header(&o),
        "bye" => Incoming::Bye,
        other => {
            return Err(garbage(format!(
                "unknown message type {:?}",
                other.chars().take(20).collect::<String>()
            )));
        }
    }))
}

fn table_header(o: &serde_json::Map<String, Value>) -> Result<Parsed, Fault> {
    let bad = |why: String| Fault::BadTable(why);
    let shape: Vec<usize> = o
        .get("shape")
        .and_then(Value::as_array)
        .ok_or_else(|| bad("its header has no shape".into()))?
        .iter()
        .map(|d| d.as_u64().map(|d| d as usize))
        .collect::<Option<_>>()
        .ok_or_else(|| bad("its shape is not a list of sizes".into()))?;
    let nbytes = o
        .get("nbytes")
        .and_then(Value::as_u64)
        .ok_or_else(|| bad("its header has no nbytes".into()))?;
    if nbytes > MAX_TABLE_BYTES {
        return Err(Fault::TooBig(nbytes));
    }
    let skip = |fault: Fault| {
        Ok(Parsed::BadTable {
            fault,
            skip: nbytes,
        })
    };
    let dtype = match o.get("dtype").and_then(Value::as_str) {
        Some("<f8") | Some("float64") => Dtype::F8,
        Some("<f4") | Some("float32") => Dtype::F4,
        other => {
            return skip(bad(format!(
                "dtype {other:?}; send float64 or float32, little-endian"
            )));
        }
    };
    let item = if dtype == Dtype::F8 { 8 } else { 4 };
    let count = shape.iter().try_fold(1u64, |n, &d| n.checked_mul(d as u64));
    if shape.is_empty()
        || shape.len() > 8
        || shape.contains(&0)
        || count.and_then(|c| c.checked_mul(item)) != Some(nbytes)
    {
        return skip(bad(format!(
            "its shape {shape:?} does not hold {nbytes} bytes of {}",
            if item == 8 { "float64" } else { "float32" }
        )));
    }
    let why = match o.get("why").and_then(Value::as_str) {
        Some("save") => TableWhy::Save,
        Some("final") => TableWhy::Final,
        _ => TableWhy::Snapshot,
    };
    Ok(Parsed::TableHeader {
        shape,
        why,
        dtype,
        nbytes,
    })
}

mod outgoing;
pub use outgoing::{Outgoing, Planned};

#[cfg(test)]
mod tests {
    use super::*;

    fn read_all(bytes: &[u8]) -> Vec<Read1> {
        let mut r = Reader::new(std::io::BufReader::with_capacity(7, bytes));
        let mut out = Vec::new();
        loop {
            let m = r.read();
            let end =
                m == Read1::End || matches!(m, Read1::Fault(Fault::CutShort(_) | Fault::TooBig(_)));
            out.push(m);
            if end {
                return out;
            }
        }
    }

    #[test]
    fn messages_faults_and_a_table_in_one_stream() {
        let mut s = Vec::new();
        s.extend_from_slice(b"{\"t\":\"hello\",\"protocol\":1,\"env\":\"Taxi-v3\",\"params\":[{\"name\":\"alpha\",\"value\":0.1,\"min\":0,\"max\":1}]}\n");
        s.extend_from_slice(b"not json\n");
        s.extend_from_slice(&vec![b'x'; MAX_LINE + 10]);
        s.extend_from_slice(
            b"\n{\"t\":\"episode\",\"ret\":null,\"len\":3,\"metrics\":{\"epsilon\":0.5}}\n",
        );
        s.extend_from_slice(b"{\"t\":\"table\",\"shape\":[1,2],\"dtype\":\"<f8\",\"nbytes\":16,\"why\":\"final\"}\n");
        s.extend_from_slice(&1.5f64.to_le_bytes());
        s.extend_from_slice(&(-2.0f64).to_le_bytes());
        s.extend_from_slice(b"{\"t\":\"bye\"}\n{\"t\":\"epis");
        let got = read_all(&s);
        assert!(
            matches!(&got[0], Read1::Message(m) if matches!(**m, Incoming::Hello(ref h) if h.params[0].max == Some(1.0)))
        );
        assert!(matches!(&got[1], Read1::Fault(Fault::Garbage(_))));
        assert_eq!(got[2], Read1::Fault(Fault::TooLong));
        assert!(
            matches!(&got[3], Read1::Message(m) if matches!(**m, Incoming::Episode { ret: None, len: 3, .. }))
        );
        assert_eq!(
            got[4],
            Read1::Message(Box::new(Incoming::Table {
                shape: vec![1, 2],
                why: TableWhy::Final,
                values: vec![1.5, -2.0]
            }))
        );
        assert_eq!(got[5], Read1::Message(Box::new(Incoming::Bye)));
        assert_eq!(got[6], Read1::Fault(Fault::CutShort(10)));
    }

    #[test]
    fn a_table_header_that_lies_about_its_size_is_refused() {
        let mut s = b"{\"t\":\"table\",\"shape\":[2,2],\"dtype\":\"<f8\",\"nbytes\":16}\n".to_vec();
        s.extend_from_slice(&[b'\n'; 16]);
        s.extend_from_slice(b"{\"t\":\"bye\"}\n");
        let got = read_all(&s);
        assert!(
            matches!(&got[0], Read1::Fault(Fault::BadTable(_))),
            "{got:?}"
        );
        assert_eq!(
            got[1],
            Read1::Message(Box::new(Incoming::Bye)),
            "its bytes were skipped"
        );
        let huge = format!(
            "{{\"t\":\"table\",\"shape\":[100000000],\"dtype\":\"<f8\",\"nbytes\":{}}}\n",
            800_000_000u64
        );
        assert!(matches!(
            &read_all(huge.as_bytes())[0],
            Read1::Fault(Fault::TooBig(_))
        ));
    }
}
