//! viser frames read back the way the viser client reads them (`decodeHybridMessage`), with an
//! independent zstd decoder (ruzstd): the bridge's unit tests and its viser websocket test share it.

#![allow(dead_code)]

use rmpv::Value;
use std::io::Read;

/// The content of a zstd frame.
pub fn unzstd(bytes: &[u8]) -> Vec<u8> {
    let mut src = bytes;
    let mut d = ruzstd::decoding::StreamingDecoder::new(&mut src).expect("zstd frame");
    let mut out = Vec::new();
    d.read_to_end(&mut out).expect("zstd content");
    out
}

/// A frame's msgpack document and its binary buffers.
pub fn decode_frame(frame: &[u8]) -> (Value, Vec<Vec<u8>>) {
    let n = u64::from_le_bytes(frame[..8].try_into().expect("header")) as usize;
    let z = u64::from_le_bytes(frame[8..16].try_into().expect("header")) as usize;
    let packed = unzstd(&frame[16..16 + z]);
    assert_eq!(packed.len(), n);
    let v = rmpv::decode::read_value(&mut packed.as_slice()).expect("msgpack");
    let lengths: Vec<usize> = get(&v, "binaryBufferLengths")
        .as_array()
        .expect("lengths")
        .iter()
        .map(|l| l.as_u64().expect("length") as usize)
        .collect();
    let mut at = 16 + z;
    let mut bufs = Vec::new();
    for l in lengths {
        at = at.next_multiple_of(8);
        bufs.push(frame[at..at + l].to_vec());
        at += l;
    }
    assert_eq!(at, frame.len());
    (v, bufs)
}

/// The messages of a frame.
pub fn messages(frame: &[u8]) -> Vec<Value> {
    let (v, _) = decode_frame(frame);
    get(&v, "messages").as_array().expect("messages").clone()
}

/// Field `name` of a msgpack map.
pub fn get<'a>(v: &'a Value, name: &str) -> &'a Value {
    match v {
        Value::Map(f) => f
            .iter()
            .find(|(k, _)| k.as_str() == Some(name))
            .map(|(_, v)| v)
            .unwrap_or_else(|| panic!("no field {name} in {v}")),
        _ => panic!("not a map: {v}"),
    }
}

/// A message's type name.
pub fn kind(m: &Value) -> &str {
    get(m, "type").as_str().unwrap_or("")
}
