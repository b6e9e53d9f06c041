//! Reading accessors: typed views into a buffer.
//!
//! An accessor says "`count` elements of `dimensions × component type`, starting at `offset` in
//! buffer view V, one every `stride` bytes"; the view is a byte range of a buffer. Nothing of that
//! is trusted: the last element must end inside the view and the view inside the buffer's bytes,
//! so a count the file cannot back is refused before anything is allocated for it.

use gltf::Accessor;
use gltf::accessor::{DataType, Dimensions};

use super::{Buffers, GltfError, pointer};

/// The bytes of element 0..count of `accessor`, as (slice, stride, element size), bounds-checked.
fn elements<'b>(
    accessor: &Accessor,
    buffers: &'b Buffers,
    want: &[Dimensions],
) -> Result<(&'b [u8], usize, usize, usize), GltfError> {
    let at = pointer(&["accessors", &accessor.index().to_string()]);
    if accessor.sparse().is_some() {
        return Err(GltfError::new(&at, "sparse accessors are not supported"));
    }
    if !want.contains(&accessor.dimensions()) {
        return Err(GltfError::new(
            &at,
            format!("type {:?} where {:?} was expected", accessor.dimensions(), want),
        ));
    }
    let view = accessor
        .view()
        .ok_or_else(|| GltfError::new(&at, "has no bufferView (all-zero data is not supported)"))?;
    let buffer = buffers.get(view.buffer().index());
    let view_at = pointer(&["bufferViews", &view.index().to_string()]);
    let view_end = view.offset().checked_add(view.length());
    let view_bytes = match view_end {
        Some(end) if end <= buffer.len() => &buffer[view.offset()..end],
        _ => {
            return Err(GltfError::new(
                &view_at,
                format!(
                    "bytes {}..{} are outside buffer {} ({} bytes)",
                    view.offset(),
                    view.offset() as u128 + view.length() as u128,
                    view.buffer().index(),
                    buffer.len()
                ),
            ));
        }
    };
    let size = accessor.size();
    let stride = view.stride().unwrap_or(size);
    if stride < size {
        return Err(GltfError::new(
            &view_at,
            format!("byteStride {stride} is smaller than an element ({size} bytes)"),
        ));
    }
    let count = accessor.count();
    // The last element ends at offset + stride·(count − 1) + size, which must fit in the view.
    let end = match count {
        0 => Some(accessor.offset()),
        n => (n - 1)
            .checked_mul(stride)
            .and_then(|x| x.checked_add(size))
            .and_then(|x| x.checked_add(accessor.offset())),
    };
    match end {
        Some(end) if end <= view_bytes.len() => {}
        _ => {
            return Err(GltfError::new(
                &at,
                format!(
                    "{count} elements of {size} bytes (stride {stride}, offset {}) do not fit in \
                     bufferView {} ({} bytes)",
                    accessor.offset(),
                    view.index(),
                    view_bytes.len()
                ),
            ));
        }
    }
    Ok((&view_bytes[accessor.offset()..], stride, size, count))
}

/// A `VEC3` of 32-bit floats (positions), every component finite.
pub(super) fn read_vec3(accessor: &Accessor, buffers: &Buffers) -> Result<Vec<[f32; 3]>, GltfError> {
    let at = pointer(&["accessors", &accessor.index().to_string()]);
    if accessor.data_type() != DataType::F32 || accessor.normalized() {
        return Err(GltfError::new(
            &at,
            format!(
                "component type {:?} where FLOAT was expected",
                accessor.data_type()
            ),
        ));
    }
    let (bytes, stride, _, count) = elements(accessor, buffers, &[Dimensions::Vec3])?;
    let mut out = Vec::with_capacity(count);
    for i in 0..count {
        let e = &bytes[i * stride..i * stride + 12];
        let f = |k: usize| f32::from_le_bytes([e[4 * k], e[4 * k + 1], e[4 * k + 2], e[4 * k + 3]]);
        let v = [f(0), f(1), f(2)];
        if !v.iter().all(|c| c.is_finite()) {
            return Err(GltfError::new(&at, format!("element {i} is not finite: {v:?}")));
        }
        out.push(v);
    }
    Ok(out)
}

/// A `SCALAR` of unsigned bytes, shorts or ints (triangle indices).
pub(super) fn read_indices(accessor: &Accessor, buffers: &Buffers) -> Result<Vec<u32>, GltfError> {
    let at = pointer(&["accessors", &accessor.index().to_string()]);
    let (bytes, stride, size, count) = elements(accessor, buffers, &[Dimensions::Scalar])?;
    match accessor.data_type() {
        DataType::U8 | DataType::U16 | DataType::U32 => {}
        other => {
            return Err(GltfError::new(
                &at,
                format!("index component type {other:?} is not an unsigned integer"),
            ));
        }
    }
    Ok((0..count)
        .map(|i| {
            let e = &bytes[i * stride..i * stride + size];
            match size {
                1 => e[0] as u32,
                2 => u16::from_le_bytes([e[0], e[1]]) as u32,
                _ => u32::from_le_bytes([e[0], e[1], e[2], e[3]]),
            }
        })
        .collect())
}
