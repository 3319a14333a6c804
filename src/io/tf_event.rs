//! TensorBoard's `Event` messages, the few fields scalars and text use, encoded and decoded as
//! protobuf by hand (field numbers from `event.proto`, `summary.proto` and `tensor.proto`):
//! an event's wall time (1, double), step (2, int64), file version (3, string) and summary
//! (5); a summary value's tag (1), `simple_value` (2, float: PyTorch's and tensorboardX's
//! scalars), tensor (8: TensorFlow 2's scalars, and text) and metadata (9: the plugin name).

/// One event: when, at which step, and its values.
#[derive(Clone, Debug, PartialEq)]
pub struct Event {
    pub wall_time: f64,
    pub step: i64,
    pub file_version: Option<String>,
    pub values: Vec<(String, Value)>,
}

/// A summary value of the kinds rltui writes and reads.
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    /// A scalar: written as a float32 `simple_value` (what PyTorch writes); read from that or
    /// a float or double tensor (TensorFlow 2, `new_style` PyTorch), a double kept whole.
    Scalar(f64),
    Text(String),
}

/// The version string every event file starts with.
pub const FILE_VERSION: &str = "brain.Event:2";

const DT_FLOAT: u64 = 1;
const DT_DOUBLE: u64 = 2;
const DT_STRING: u64 = 7;

fn varint(out: &mut Vec<u8>, mut v: u64) {
    while v >= 0x80 {
        out.push((v as u8) | 0x80);
        v >>= 7;
    }
    out.push(v as u8);
}

fn key(out: &mut Vec<u8>, field: u32, wire: u8) {
    varint(out, (u64::from(field) << 3) | u64::from(wire));
}

fn bytes_field(out: &mut Vec<u8>, field: u32, data: &[u8]) {
    key(out, field, 2);
    varint(out, data.len() as u64);
    out.extend_from_slice(data);
}

/// The event's protobuf bytes.
pub fn encode(e: &Event) -> Vec<u8> {
    let mut out = Vec::new();
    key(&mut out, 1, 1);
    out.extend_from_slice(&e.wall_time.to_le_bytes());
    if e.step != 0 {
        key(&mut out, 2, 0);
        varint(&mut out, e.step as u64);
    }
    if let Some(v) = &e.file_version {
        bytes_field(&mut out, 3, v.as_bytes());
    }
    if !e.values.is_empty() {
        let mut summary = Vec::new();
        for (tag, value) in &e.values {
            let mut v = Vec::new();
            bytes_field(&mut v, 1, tag.as_bytes());
            match value {
                Value::Scalar(x) => {
                    key(&mut v, 2, 5);
                    v.extend_from_slice(&(*x as f32).to_le_bytes());
                }
                Value::Text(text) => {
                    let mut tensor = Vec::new();
                    key(&mut tensor, 1, 0);
                    varint(&mut tensor, DT_STRING);
                    bytes_field(&mut tensor, 2, &[]);
                    bytes_field(&mut tensor, 8, text.as_bytes());
                    bytes_field(&mut v, 8, &tensor);
                    let mut plugin = Vec::new();
                    bytes_field(&mut plugin, 1, b"text");
                    let mut metadata = Vec::new();
                    bytes_field(&mut metadata, 1, &plugin);
                    bytes_field(&mut v, 9, &metadata);
                }
            }
            bytes_field(&mut summary, 1, &v);
        }
        bytes_field(&mut out, 5, &summary);
    }
    out
}

/// A run of scalars at one step encoded straight onto the end of `out`: the event [`encode`]
/// makes of them, without its allocations. `values` are the values' pre-encoded heads (from
/// [`scalar_head`]) with their numbers.
pub fn encode_scalars(out: &mut Vec<u8>, wall_time: f64, step: i64, values: &[(&[u8], f32)]) {
    let summary: usize = values.iter().map(|(head, _)| head.len() + 4).sum();
    begin_summary(out, wall_time, step, summary);
    for (head, v) in values {
        out.extend_from_slice(head);
        out.extend_from_slice(&v.to_le_bytes());
    }
}

/// An event's time and step and the head of its summary of `summary_len` bytes, which the
/// caller appends next (scalar values as [`scalar_head`] and the float each).
pub fn begin_summary(out: &mut Vec<u8>, wall_time: f64, step: i64, summary_len: usize) {
    // Made on the stack and appended once: this runs for every metrics row.
    fn put_varint(buf: &mut [u8; 32], at: &mut usize, mut v: u64) {
        while v >= 0x80 {
            buf[*at] = (v as u8) | 0x80;
            *at += 1;
            v >>= 7;
        }
        buf[*at] = v as u8;
        *at += 1;
    }
    let mut buf = [0u8; 32];
    buf[0] = (1 << 3) | 1;
    buf[1..9].copy_from_slice(&wall_time.to_le_bytes());
    let mut at = 9;
    if step != 0 {
        buf[at] = 2 << 3;
        at += 1;
        put_varint(&mut buf, &mut at, step as u64);
    }
    buf[at] = (5 << 3) | 2;
    at += 1;
    put_varint(&mut buf, &mut at, summary_len as u64);
    out.extend_from_slice(&buf[..at]);
}

/// A scalar summary value's bytes up to its float: the value's key and length, its tag, and
/// the `simple_value` key.
pub fn scalar_head(tag: &str) -> Vec<u8> {
    let mut value = Vec::new();
    bytes_field(&mut value, 1, tag.as_bytes());
    key(&mut value, 2, 5);
    let mut head = Vec::new();
    key(&mut head, 1, 2);
    varint(&mut head, value.len() as u64 + 4);
    head.extend_from_slice(&value);
    head
}

/// One field of a message: its number and its payload.
enum Field<'a> {
    Varint(u64),
    Fixed64([u8; 8]),
    Bytes(&'a [u8]),
    Fixed32([u8; 4]),
}

/// The fields of a message, or `None` where it is not protobuf.
fn fields(mut data: &[u8]) -> Option<Vec<(u32, Field<'_>)>> {
    fn read_varint(data: &mut &[u8]) -> Option<u64> {
        let mut v = 0u64;
        for shift in (0..64).step_by(7) {
            let (&b, rest) = data.split_first()?;
            *data = rest;
            v |= u64::from(b & 0x7f) << shift;
            if b & 0x80 == 0 {
                return Some(v);
            }
        }
        None
    }
    let mut out = Vec::new();
    while !data.is_empty() {
        let k = read_varint(&mut data)?;
        let field = u32::try_from(k >> 3).ok()?;
        let f = match k & 7 {
            0 => Field::Varint(read_varint(&mut data)?),
            1 => {
                let (b, rest) = data.split_at_checked(8)?;
                data = rest;
                Field::Fixed64(b.try_into().ok()?)
            }
            2 => {
                let n = usize::try_from(read_varint(&mut data)?).ok()?;
                let (b, rest) = data.split_at_checked(n)?;
                data = rest;
                Field::Bytes(b)
            }
            5 => {
                let (b, rest) = data.split_at_checked(4)?;
                data = rest;
                Field::Fixed32(b.try_into().ok()?)
            }
            _ => return None,
        };
        out.push((field, f));
    }
    Some(out)
}

/// A summary value's tensor as a scalar (float or double, in `float_val`/`double_val` or
/// `tensor_content`) or a text.
fn tensor_value(data: &[u8]) -> Option<Value> {
    let mut dtype = 0;
    let mut content: Option<&[u8]> = None;
    let mut float: Option<f32> = None;
    let mut double: Option<f64> = None;
    let mut text: Option<String> = None;
    // A histogram or an image is a tensor too: only one of a single element is a scalar.
    let mut scalar_shape = true;
    for (n, f) in fields(data)? {
        match (n, f) {
            (1, Field::Varint(d)) => dtype = d,
            (2, Field::Bytes(shape)) => scalar_shape = is_single(shape)?,
            (4, Field::Bytes(b)) => content = Some(b),
            (5, Field::Fixed32(b)) => float = Some(f32::from_le_bytes(b)),
            (5, Field::Bytes(b)) if b.len() >= 4 => {
                float = Some(f32::from_le_bytes(b[..4].try_into().ok()?))
            }
            (6, Field::Fixed64(b)) => double = Some(f64::from_le_bytes(b)),
            (6, Field::Bytes(b)) if b.len() >= 8 => {
                double = Some(f64::from_le_bytes(b[..8].try_into().ok()?))
            }
            (8, Field::Bytes(b)) => text = Some(String::from_utf8_lossy(b).into_owned()),
            _ => {}
        }
    }
    match dtype {
        _ if !scalar_shape => None,
        DT_FLOAT => float
            .or_else(|| Some(f32::from_le_bytes(content?.get(..4)?.try_into().ok()?)))
            .map(|x| Value::Scalar(f64::from(x))),
        DT_DOUBLE => double
            .or_else(|| Some(f64::from_le_bytes(content?.get(..8)?.try_into().ok()?)))
            .map(Value::Scalar),
        DT_STRING => text.map(Value::Text),
        _ => None,
    }
}

/// Whether a `TensorShapeProto` is of one element (no dimensions, or all of size 1).
fn is_single(shape: &[u8]) -> Option<bool> {
    let mut single = true;
    for (n, f) in fields(shape)? {
        match (n, f) {
            (2, Field::Bytes(dim)) => {
                for (n, f) in fields(dim)? {
                    if let (1, Field::Varint(size)) = (n, f) {
                        single &= size == 1;
                    }
                }
            }
            (3, Field::Varint(unknown_rank)) => single &= unknown_rank == 0,
            _ => {}
        }
    }
    Some(single)
}

/// The event in `data`, or `None` where it is not one. Values of kinds rltui does not read
/// (images, histograms) are left out.
pub fn decode(data: &[u8]) -> Option<Event> {
    let mut e = Event {
        wall_time: 0.0,
        step: 0,
        file_version: None,
        values: Vec::new(),
    };
    for (n, f) in fields(data)? {
        match (n, f) {
            (1, Field::Fixed64(b)) => e.wall_time = f64::from_le_bytes(b),
            (2, Field::Varint(s)) => e.step = s as i64,
            (3, Field::Bytes(b)) => e.file_version = Some(String::from_utf8_lossy(b).into_owned()),
            (5, Field::Bytes(summary)) => {
                for (n, f) in fields(summary)? {
                    let (1, Field::Bytes(value)) = (n, f) else {
                        continue;
                    };
                    let mut tag = String::new();
                    let mut v = None;
                    for (n, f) in fields(value)? {
                        match (n, f) {
                            (1, Field::Bytes(b)) => tag = String::from_utf8_lossy(b).into_owned(),
                            (2, Field::Fixed32(b)) => {
                                v = Some(Value::Scalar(f64::from(f32::from_le_bytes(b))))
                            }
                            (8, Field::Bytes(t)) => v = v.or_else(|| tensor_value(t)),
                            _ => {}
                        }
                    }
                    if let Some(v) = v {
                        e.values.push((tag, v));
                    }
                }
            }
            _ => {}
        }
    }
    Some(e)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn events_read_back_what_was_written() {
        let events = [
            Event {
                wall_time: 1_765_800_000.25,
                step: 0,
                file_version: Some(FILE_VERSION.into()),
                values: vec![],
            },
            Event {
                wall_time: 1_765_800_001.5,
                step: 123_456_789_012,
                file_version: None,
                values: vec![
                    ("charts/episodic_return".into(), Value::Scalar(-199.5)),
                    ("charts/epsilon".into(), Value::Scalar(0.015625)),
                    ("changes".into(), Value::Text("alpha 0.1 → 0.2".into())),
                ],
            },
        ];
        for e in &events {
            assert_eq!(decode(&encode(e)).as_ref(), Some(e));
        }
    }

    #[test]
    fn the_fast_scalar_encoding_is_the_general_one() {
        let tags = ["charts/episodic_return", "charts/epsilon"];
        let heads: Vec<Vec<u8>> = tags.iter().map(|t| scalar_head(t)).collect();
        let mut out = Vec::new();
        encode_scalars(&mut out, 12.5, 300, &[(&heads[0], 1.5), (&heads[1], 0.25)]);
        // Onto the end of what the buffer holds.
        let mut after = vec![7u8];
        encode_scalars(
            &mut after,
            12.5,
            300,
            &[(&heads[0], 1.5), (&heads[1], 0.25)],
        );
        assert_eq!(after[1..], out[..]);
        let e = Event {
            wall_time: 12.5,
            step: 300,
            file_version: None,
            values: vec![
                (tags[0].into(), Value::Scalar(1.5)),
                (tags[1].into(), Value::Scalar(0.25)),
            ],
        };
        assert_eq!(out, encode(&e));
    }

    #[test]
    fn a_tensorflow_2_scalar_is_read_from_its_tensor() {
        // Summary.Value { tag: "loss", tensor: { dtype: DT_FLOAT, tensor_shape: {},
        // tensor_content: 1.5f32 } }, as tf.summary.scalar writes it.
        let mut tensor = Vec::new();
        key(&mut tensor, 1, 0);
        varint(&mut tensor, DT_FLOAT);
        bytes_field(&mut tensor, 2, &[]);
        bytes_field(&mut tensor, 4, &1.5f32.to_le_bytes());
        let mut value = Vec::new();
        bytes_field(&mut value, 1, b"loss");
        bytes_field(&mut value, 8, &tensor);
        let mut summary = Vec::new();
        bytes_field(&mut summary, 1, &value);
        let mut event = Vec::new();
        key(&mut event, 2, 0);
        varint(&mut event, 7);
        bytes_field(&mut event, 5, &summary);
        let e = decode(&event).unwrap();
        assert_eq!(e.step, 7);
        assert_eq!(e.values, [("loss".to_string(), Value::Scalar(1.5))]);
        assert_eq!(decode(&[0xff, 0xff]), None, "not protobuf");
    }
}
