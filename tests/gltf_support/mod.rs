//! Taking a GLB apart and putting it back together, for tests that break one thing in a real
//! Blender file.

#![allow(dead_code)]

use serde_json::Value;

/// The JSON and BIN chunks of a GLB (the container is checked by the reader, not here).
pub fn split(glb: &[u8]) -> (Value, Vec<u8>) {
    let u32_at = |i: usize| u32::from_le_bytes(glb[i..i + 4].try_into().unwrap()) as usize;
    let json_len = u32_at(12);
    let json = serde_json::from_slice(&glb[20..20 + json_len]).unwrap();
    let bin_start = 20 + json_len;
    let bin = if bin_start + 8 <= glb.len() {
        let len = u32_at(bin_start);
        glb[bin_start + 8..bin_start + 8 + len].to_vec()
    } else {
        Vec::new()
    };
    (json, bin)
}

/// A GLB of the given JSON text and BIN chunk, chunks padded to 4 bytes as the spec asks.
pub fn join_text(json: &[u8], bin: &[u8]) -> Vec<u8> {
    let mut json = json.to_vec();
    while !json.len().is_multiple_of(4) {
        json.push(b' ');
    }
    let mut bin = bin.to_vec();
    while !bin.len().is_multiple_of(4) {
        bin.push(0);
    }
    let total = 12 + 8 + json.len() + if bin.is_empty() { 0 } else { 8 + bin.len() };
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(json.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&json);
    if !bin.is_empty() {
        out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
        out.extend_from_slice(b"BIN\0");
        out.extend_from_slice(&bin);
    }
    out
}

pub fn join(json: &Value, bin: &[u8]) -> Vec<u8> {
    join_text(&serde_json::to_vec(json).unwrap(), bin)
}
