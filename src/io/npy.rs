//! numpy's `.npy` format (version 1.0) for float64 tables: what `numpy.load` expects.
//!
//! Written by hand: the format is a 10-byte preamble, a Python-literal header and the raw
//! little-endian values, and owning both directions keeps the reader strict about what it
//! accepts from files made elsewhere.

use anyhow::{Result, bail};

/// A `.npy` image of a C-order float64 array.
pub fn to_bytes(shape: &[usize], values: &[f64]) -> Vec<u8> {
    assert_eq!(
        shape.iter().product::<usize>(),
        values.len(),
        "shape and values"
    );
    let dims: Vec<String> = shape.iter().map(|d| d.to_string()).collect();
    let shape_text = if dims.len() == 1 {
        format!("({},)", dims[0])
    } else {
        format!("({})", dims.join(", "))
    };
    let mut header = format!("{{'descr': '<f8', 'fortran_order': False, 'shape': {shape_text}, }}");
    // Pad with spaces so the data starts on a 64-byte boundary, ending in a newline.
    let unpadded = 10 + header.len() + 1;
    header.push_str(&" ".repeat((64 - unpadded % 64) % 64));
    header.push('\n');
    let mut out = Vec::with_capacity(10 + header.len() + values.len() * 8);
    out.extend_from_slice(b"\x93NUMPY\x01\x00");
    out.extend_from_slice(&(header.len() as u16).to_le_bytes());
    out.extend_from_slice(header.as_bytes());
    for v in values {
        out.extend_from_slice(&v.to_le_bytes());
    }
    out
}

/// Reads a C-order float64 (or float32) `.npy` image: its shape and values.
pub fn from_bytes(bytes: &[u8]) -> Result<(Vec<usize>, Vec<f64>)> {
    if bytes.len() < 10 || &bytes[..6] != b"\x93NUMPY" {
        bail!("not a .npy file (it does not start with numpy's magic bytes)");
    }
    let (major, header_len, start) = match bytes[6] {
        1 => (1, u16::from_le_bytes([bytes[8], bytes[9]]) as usize, 10),
        2 | 3 if bytes.len() >= 12 => (
            bytes[6],
            u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]) as usize,
            12,
        ),
        v => bail!(".npy format version {v} is not supported"),
    };
    let _ = major;
    let Some(header) = bytes.get(start..start + header_len) else {
        bail!(".npy header is cut short (the file is truncated)");
    };
    let header =
        std::str::from_utf8(header).map_err(|_| anyhow::anyhow!(".npy header is not text"))?;
    let field = |name: &str| -> Result<&str> {
        let key = format!("'{name}':");
        let at = header
            .find(&key)
            .ok_or_else(|| anyhow::anyhow!(".npy header has no '{name}'"))?;
        // numpy takes the last of a key given twice, a first-match reader the first: such a
        // header means two things, and is refused.
        if header.matches(&key).nth(1).is_some() {
            bail!(".npy header gives '{name}' twice");
        }
        Ok(header[at + key.len()..].trim_start())
    };
    let descr = field("descr")?;
    let width = if descr.starts_with("'<f8'") {
        8
    } else if descr.starts_with("'<f4'") {
        4
    } else {
        bail!(
            ".npy holds {} values; a float64 ('<f8') or float32 table is needed",
            descr.split(',').next().unwrap_or("?")
        );
    };
    if field("fortran_order")?.starts_with("True") {
        bail!(".npy array is in Fortran order; save it with numpy.ascontiguousarray first");
    }
    let shape_text = field("shape")?
        .strip_prefix('(')
        .ok_or_else(|| anyhow::anyhow!(".npy shape is malformed"))?;
    let close = shape_text
        .find(')')
        .ok_or_else(|| anyhow::anyhow!(".npy shape is malformed"))?;
    // A Python tuple: `(500, 6)`, `(4,)`, `()`; one trailing comma at most.
    let mut dims: Vec<&str> = shape_text[..close].split(',').map(str::trim).collect();
    if dims.last() == Some(&"") {
        dims.pop();
    }
    let shape = dims
        .iter()
        .map(|s| s.parse::<usize>())
        .collect::<Result<Vec<usize>, _>>()
        .map_err(|_| anyhow::anyhow!(".npy shape is malformed"))?;
    let count = shape
        .iter()
        .try_fold(1usize, |acc, d| acc.checked_mul(*d))
        .ok_or_else(|| anyhow::anyhow!(".npy shape is too large"))?;
    let data = &bytes[start + header_len..];
    let needed = count
        .checked_mul(width)
        .ok_or_else(|| anyhow::anyhow!(".npy shape is too large"))?;
    if data.len() != needed {
        bail!(
            ".npy data holds {} bytes but shape {:?} needs {} (the file is truncated or corrupt)",
            data.len(),
            shape,
            needed
        );
    }
    let values = if width == 8 {
        data.chunks_exact(8)
            .map(|c| f64::from_le_bytes(c.try_into().expect("8 bytes")))
            .collect()
    } else {
        data.chunks_exact(4)
            .map(|c| f32::from_le_bytes(c.try_into().expect("4 bytes")) as f64)
            .collect()
    };
    Ok((shape, values))
}

#[cfg(test)]
mod header_tests {
    fn with_header(h: &str) -> Vec<u8> {
        let mut header = h.to_string();
        while !(10 + header.len() + 1).is_multiple_of(64) {
            header.push(' ');
        }
        header.push('\n');
        let mut b = b"\x93NUMPY\x01\x00".to_vec();
        b.extend_from_slice(&(header.len() as u16).to_le_bytes());
        b.extend_from_slice(header.as_bytes());
        b.extend_from_slice(&[0u8; 8 * 4]);
        b
    }

    #[test]
    fn a_key_given_twice_and_a_shape_with_empty_dimensions_are_refused() {
        let ok = "{'descr': '<f8', 'fortran_order': False, 'shape': (4,), }";
        assert!(super::from_bytes(&with_header(ok)).is_ok());
        let ok = "{'descr': '<f8', 'fortran_order': False, 'shape': (2, 2), }";
        assert!(super::from_bytes(&with_header(ok)).is_ok());
        let twice = "{'descr': '<i8', 'descr': '<f8', 'fortran_order': False, 'shape': (4,), }";
        let e = super::from_bytes(&with_header(twice))
            .unwrap_err()
            .to_string();
        assert!(e.contains("twice"), "{e}");
        for shape in ["(4, 1,,)", "(,4)", "(4,,)", "(2, , 2)"] {
            let h = format!("{{'descr': '<f8', 'fortran_order': False, 'shape': {shape}, }}");
            let e = super::from_bytes(&with_header(&h)).unwrap_err().to_string();
            assert!(e.contains("malformed"), "{shape}: {e}");
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_alignment() {
        let bytes = to_bytes(&[2, 3], &[1.0, 2.0, 3.0, 4.0, 5.0, -0.0]);
        assert_eq!(
            (10 + u16::from_le_bytes([bytes[8], bytes[9]]) as usize) % 64,
            0
        );
        let (shape, values) = from_bytes(&bytes).unwrap();
        assert_eq!(shape, vec![2, 3]);
        assert_eq!(values[5].to_bits(), (-0.0f64).to_bits());
        let (shape, _) = from_bytes(&to_bytes(&[4], &[0.0; 4])).unwrap();
        assert_eq!(shape, vec![4]);
    }

    #[test]
    fn foreign_and_truncated_files_are_errors() {
        assert!(from_bytes(b"\x89PNG\r\n\x1a\n....").is_err());
        let bytes = to_bytes(&[2, 2], &[1.0; 4]);
        assert!(from_bytes(&bytes[..bytes.len() - 1]).is_err());
        assert!(from_bytes(&bytes[..20]).is_err());
        // A header that claims more values than memory holds is an error, not an overflow.
        let header =
            b"{'descr': '<f8', 'fortran_order': False, 'shape': (4611686018427387904, 2), }\n";
        let mut huge = b"\x93NUMPY\x01\x00".to_vec();
        huge.extend_from_slice(&(header.len() as u16).to_le_bytes());
        huge.extend_from_slice(header);
        huge.extend_from_slice(&[0; 16]);
        let e = from_bytes(&huge).unwrap_err().to_string();
        assert!(e.contains("too large") || e.contains("truncated"), "{e}");
    }
}
