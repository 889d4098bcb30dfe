//! Metrics from TensorBoard event files, read by hand.
//!
//! A file is a sequence of TFRecords: a little-endian u64 length, the masked
//! CRC-32C of those 8 bytes, the data, the masked CRC-32C of the data. Each
//! record's data is an `Event` protobuf (tensorflow/core/util/event.proto):
//! `step` (field 2, int64) and `summary` (5), whose `Value`s (1) carry a
//! `tag` (1) and either a `simple_value` (2, float) or a scalar `tensor` (8,
//! a `TensorProto`: `dtype` 1, `tensor_content` 4, `float_val` 5,
//! `double_val` 6, `int_val` 7, `int64_val` 10) — `torch.utils.tensorboard`
//! writes the first, TensorFlow 2's `tf.summary.scalar` the second.
//!
//! A record whose data fails its CRC is skipped; a length that fails its CRC,
//! or a record cut short at the end of the file (a killed program), ends the
//! file: the complete records before it are used, and the reason is noted.

use super::normalise::Points;
use crate::tensorboard::masked_crc;
use std::path::Path;

/// The `(step, value)` points of each `(metric, tag)` in `wanted`, in file order.
pub fn read(path: &Path, wanted: &[(&str, &str)], points: &mut Points) -> Result<(), String> {
    let bytes = std::fs::read(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let mut at = 0;
    let mut skipped = 0;
    while at < bytes.len() {
        let Some(head) = bytes.get(at..at + 12) else {
            points
                .notes
                .push(format!("{}: cut short in a record's header at byte {at} (the rest left out)", path.display()));
            break;
        };
        let len_bytes = &head[..8];
        if u32::from_le_bytes(head[8..12].try_into().expect("4 bytes")) != masked_crc(len_bytes) {
            points
                .notes
                .push(format!("{}: a record length fails its CRC at byte {at} (the rest left out)", path.display()));
            break;
        }
        let len = u64::from_le_bytes(len_bytes.try_into().expect("8 bytes")) as usize;
        let Some(record) = bytes.get(at + 12..(at + 12).saturating_add(len).saturating_add(4)) else {
            points.notes.push(format!("{}: its last record is cut short at byte {at} (left out)", path.display()));
            break;
        };
        let (data, crc) = record.split_at(len);
        at += 12 + len + 4;
        if u32::from_le_bytes(crc.try_into().expect("4 bytes")) != masked_crc(data) {
            skipped += 1;
            continue;
        }
        if let Some((step, values)) = event(data) {
            for (tag, value) in values {
                if !points.tags.contains(&tag) {
                    points.tags.insert(tag.clone());
                }
                for &(metric, wanted_tag) in wanted {
                    if tag == wanted_tag {
                        points.push(metric, step as f64, value);
                    }
                }
            }
        }
    }
    if skipped > 0 {
        points.notes.push(format!("{}: {skipped} record(s) fail their data CRC (skipped)", path.display()));
    }
    Ok(())
}

/// Protobuf wire reading: just what the messages above need.
struct Wire<'a> {
    bytes: &'a [u8],
    at: usize,
}

/// One field: its number and its payload.
enum Field<'a> {
    Varint(u64),
    Fixed64([u8; 8]),
    Fixed32([u8; 4]),
    Bytes(&'a [u8]),
}

impl<'a> Wire<'a> {
    fn new(bytes: &'a [u8]) -> Self {
        Wire { bytes, at: 0 }
    }

    fn varint(&mut self) -> Option<u64> {
        let mut v = 0u64;
        for shift in (0..64).step_by(7) {
            let b = *self.bytes.get(self.at)?;
            self.at += 1;
            v |= u64::from(b & 0x7f) << shift;
            if b & 0x80 == 0 {
                return Some(v);
            }
        }
        None
    }

    fn take(&mut self, n: usize) -> Option<&'a [u8]> {
        let out = self.bytes.get(self.at..self.at.checked_add(n)?)?;
        self.at += n;
        Some(out)
    }

    /// The next field, `None` at the end (or on malformed bytes).
    fn field(&mut self) -> Option<(u64, Field<'a>)> {
        if self.at >= self.bytes.len() {
            return None;
        }
        let key = self.varint()?;
        let field = match key & 7 {
            0 => Field::Varint(self.varint()?),
            1 => Field::Fixed64(self.take(8)?.try_into().ok()?),
            2 => {
                let n = usize::try_from(self.varint()?).ok()?;
                Field::Bytes(self.take(n)?)
            }
            5 => Field::Fixed32(self.take(4)?.try_into().ok()?),
            _ => return None,
        };
        Some((key >> 3, field))
    }
}

/// An `Event`'s step and scalar values, `None` when it is malformed.
fn event(data: &[u8]) -> Option<(i64, Vec<(String, f64)>)> {
    let mut w = Wire::new(data);
    let (mut step, mut values) = (0i64, Vec::new());
    while let Some((number, field)) = w.field() {
        match (number, field) {
            (2, Field::Varint(v)) => step = v as i64,
            (5, Field::Bytes(summary)) => {
                let mut s = Wire::new(summary);
                while let Some((number, field)) = s.field() {
                    if let (1, Field::Bytes(value)) = (number, field) {
                        if let Some(v) = summary_value(value) {
                            values.push(v);
                        }
                    }
                }
            }
            _ => {}
        }
    }
    Some((step, values))
}

/// A `Summary.Value` holding a scalar: its tag and value.
fn summary_value(data: &[u8]) -> Option<(String, f64)> {
    let mut w = Wire::new(data);
    let (mut tag, mut value) = (None, None);
    while let Some((number, field)) = w.field() {
        match (number, field) {
            (1, Field::Bytes(t)) => tag = Some(String::from_utf8_lossy(t).into_owned()),
            (2, Field::Fixed32(f)) => value = Some(f64::from(f32::from_le_bytes(f))),
            (8, Field::Bytes(tensor)) => value = tensor_scalar(tensor).or(value),
            _ => {}
        }
    }
    Some((tag?, value?))
}

/// The one number of a scalar `TensorProto`.
fn tensor_scalar(data: &[u8]) -> Option<f64> {
    const DT_FLOAT: u64 = 1;
    const DT_DOUBLE: u64 = 2;
    const DT_INT32: u64 = 3;
    const DT_INT64: u64 = 9;
    let mut w = Wire::new(data);
    let (mut dtype, mut content, mut value) = (0, None, None);
    while let Some((number, field)) = w.field() {
        match (number, field) {
            (1, Field::Varint(d)) => dtype = d,
            (4, Field::Bytes(c)) => content = Some(c),
            (5, Field::Fixed32(f)) => value = Some(f64::from(f32::from_le_bytes(f))),
            (5, Field::Bytes(packed)) if packed.len() >= 4 => {
                value = Some(f64::from(f32::from_le_bytes(packed[..4].try_into().ok()?)))
            }
            (6, Field::Fixed64(f)) => value = Some(f64::from_le_bytes(f)),
            (6, Field::Bytes(packed)) if packed.len() >= 8 => {
                value = Some(f64::from_le_bytes(packed[..8].try_into().ok()?))
            }
            (7 | 10, Field::Varint(v)) => value = Some(v as i64 as f64),
            (7 | 10, Field::Bytes(packed)) => value = Wire::new(packed).varint().map(|v| v as i64 as f64),
            _ => {}
        }
    }
    value.or_else(|| {
        let c = content?;
        match dtype {
            DT_FLOAT => Some(f64::from(f32::from_le_bytes(c.get(..4)?.try_into().ok()?))),
            DT_DOUBLE => Some(f64::from_le_bytes(c.get(..8)?.try_into().ok()?)),
            DT_INT32 => Some(f64::from(i32::from_le_bytes(c.get(..4)?.try_into().ok()?))),
            DT_INT64 => Some(i64::from_le_bytes(c.get(..8)?.try_into().ok()?) as f64),
            _ => None,
        }
    })
}
