//! Buffers and accessors, read with every offset, stride and count checked.
//!
//! The `gltf` crate's own reader (`Primitive::reader`) is not used: in gltf 1.4.1 it computes
//! `count - 1` and `stride * (count - 1)` unchecked (an accessor of count 0 overflows), asserts
//! in debug builds when a component type does not match what it reads, and unwraps a sparse
//! accessor's values when there are fewer than its indices. Here each of those is an
//! [`ImportErrorKind::BadAccessor`] naming the accessor.

use gltf::Document;
use gltf::accessor::{DataType, Dimensions};
use gltf::buffer::{Source, View};
use meshcolors::Limits;

use super::uri::{self, Uri};
use crate::import::access::{AccessError, AccessRule, Files};
use crate::import::{ImportError, ImportErrorKind};

/// The buffers of a document, read when first needed (a buffer only an animation uses is
/// never read).
pub(super) struct Buffers<'d> {
    doc: &'d Document,
    file: &'d str,
    files: &'d Files,
    limits: &'d Limits,
    /// The GLB `BIN` chunk, until a buffer takes it.
    blob: Option<Vec<u8>>,
    /// The bytes of the glTF file (JSON and binary chunk): the most elements an accessor
    /// without a buffer view may have (it describes them with no bytes of its own).
    described: u64,
    data: Vec<Option<Vec<u8>>>,
}

impl<'d> Buffers<'d> {
    pub(super) fn new(
        doc: &'d Document,
        described: u64,
        blob: Option<Vec<u8>>,
        file: &'d str,
        files: &'d Files,
        limits: &'d Limits,
    ) -> Self {
        Buffers {
            doc,
            file,
            files,
            limits,
            blob,
            described,
            data: doc.buffers().map(|_| None).collect(),
        }
    }

    fn error(&self, location: String, kind: ImportErrorKind) -> ImportError {
        ImportError::new(self.file, Some(location), kind)
    }

    /// The bytes of buffer `index`, read on first use. Errors:
    /// [`ImportErrorKind::Resource`] for a buffer that cannot be had or is shorter than its
    /// `byteLength`.
    fn buffer(&mut self, index: usize) -> Result<&[u8], ImportError> {
        if self.data[index].is_none() {
            let buffer = self
                .doc
                .buffers()
                .nth(index)
                .expect("buffer indices come from the validated document");
            let location = format!("buffer {index}");
            let (what, bytes) = match buffer.source() {
                Source::Bin => (
                    format!("buffer {index} (the GLB binary chunk)"),
                    self.blob
                        .take()
                        .ok_or_else(|| "the file has no binary chunk".to_string()),
                ),
                Source::Uri(u) => {
                    let shown = if u.starts_with("data:") {
                        format!("buffer {index} (a data: URI)")
                    } else {
                        format!("buffer {index} ({u})")
                    };
                    let bytes = match uri::parse(u) {
                        Ok(Uri::Data(b)) => Ok(b),
                        Ok(Uri::Relative(path)) => match self.files.folder() {
                            Some(base) => match self.files.read(&path, base, "buffer URI") {
                                Ok(read) => Ok(read.bytes),
                                Err(e @ ImportErrorKind::Read(_)) => Err(e.to_string()),
                                // A refusal or a limit is the error itself, not a reason.
                                Err(kind) => return Err(self.error(location, kind)),
                            },
                            None => Err("not read: the glTF was parsed without a folder".into()),
                        },
                        Err(uri::Refused::Scheme(scheme)) => {
                            return Err(self.error(
                                location,
                                scheme_refused("buffer URI", u, scheme, self.files),
                            ));
                        }
                        Err(uri::Refused::Malformed(e)) => Err(e),
                    };
                    (shown, bytes)
                }
            };
            let bytes = bytes.map_err(|reason| {
                self.error(
                    location.clone(),
                    ImportErrorKind::Resource {
                        what: what.clone(),
                        reason,
                    },
                )
            })?;
            if bytes.len() < buffer.length() {
                return Err(self.error(
                    location,
                    ImportErrorKind::Resource {
                        what,
                        reason: format!(
                            "{} bytes, shorter than its byteLength {}",
                            bytes.len(),
                            buffer.length()
                        ),
                    },
                ));
            }
            self.data[index] = Some(bytes);
        }
        Ok(self.data[index].as_deref().unwrap_or_default())
    }

    /// The bytes of buffer view `view`. Errors: those of [`Buffers::buffer`], and
    /// [`ImportErrorKind::BadAccessor`] for a view that reaches past its buffer's `byteLength`.
    pub(super) fn view(&mut self, view: &View<'_>) -> Result<&[u8], ImportError> {
        let (offset, length) = (view.offset() as u64, view.length() as u64);
        let declared = view.buffer().length() as u64;
        // `byteOffset + byteLength` may pass u64::MAX in a hostile file: saturated, it is past
        // any buffer.
        let end = offset.saturating_add(length);
        if end > declared {
            return Err(self.error(
                format!("buffer view {}", view.index()),
                ImportErrorKind::BadAccessor(format!(
                    "byteOffset {offset} + byteLength {length} is past the {declared} bytes of \
                     buffer {}",
                    view.buffer().index()
                )),
            ));
        }
        let data = self.buffer(view.buffer().index())?;
        // `end <= byteLength <= data.len()`, checked above and in `buffer`.
        Ok(&data[offset as usize..end as usize])
    }

    pub(super) fn limits(&self) -> &Limits {
        self.limits
    }

    pub(super) fn file(&self) -> &str {
        self.file
    }
}

/// One component of type `ct` from the start of `b` (which holds at least its size).
fn component(b: &[u8], ct: DataType) -> f64 {
    match ct {
        DataType::I8 => f64::from(b[0] as i8),
        DataType::U8 => f64::from(b[0]),
        DataType::I16 => f64::from(i16::from_le_bytes([b[0], b[1]])),
        DataType::U16 => f64::from(u16::from_le_bytes([b[0], b[1]])),
        DataType::U32 => f64::from(u32::from_le_bytes([b[0], b[1], b[2], b[3]])),
        DataType::F32 => f64::from(f32::from_le_bytes([b[0], b[1], b[2], b[3]])),
    }
}

/// Pushes `count` elements of `n` components of type `ct` onto `out` (through `conv`), the
/// first at `offset` in `bytes` and each `stride` bytes after the previous.
#[allow(
    clippy::too_many_arguments,
    reason = "the strided layout is these numbers; a struct would only rename them"
)]
fn strided<T>(
    bytes: &[u8],
    offset: usize,
    stride: usize,
    count: usize,
    n: usize,
    ct: DataType,
    conv: &impl Fn(f64) -> T,
    out: &mut Vec<T>,
) -> Result<(), String> {
    let size = ct.size();
    let element = n * size;
    if stride < element {
        return Err(format!(
            "byteStride {stride} is below the element size {element}"
        ));
    }
    if count == 0 {
        return Ok(());
    }
    check_span(bytes.len(), offset, stride, count, element)?;
    for i in 0..count {
        let start = offset + i * stride;
        for c in 0..n {
            let at = start + c * size;
            out.push(conv(component(&bytes[at..at + size], ct)));
        }
    }
    Ok(())
}

/// Checks that `count` elements of `element` bytes, every `stride` bytes from `offset`, lie
/// within `len` bytes. Computed in `u128`, where no `u64` offset, stride or count can
/// overflow: a `byteOffset` near 2^64 is past the view, not a wrapped small number.
fn check_span(
    len: usize,
    offset: usize,
    stride: usize,
    count: usize,
    element: usize,
) -> Result<(), String> {
    if count == 0 {
        return Ok(());
    }
    let end = offset as u128 + stride as u128 * (count as u128 - 1) + element as u128;
    if end > len as u128 {
        return Err(format!(
            "{count} elements of {element} bytes every {stride} from byte {offset} need {end} \
             bytes, but the buffer view has {len}"
        ));
    }
    Ok(())
}

/// Reads every component of `accessor` (dense data, zeros without a buffer view, then the
/// sparse substitutions) through `conv`, `n` per element: `count * n` values.
fn read<T: Copy>(
    buffers: &mut Buffers<'_>,
    accessor: &gltf::Accessor<'_>,
    location: &str,
    conv: impl Fn(f64) -> T,
) -> Result<Vec<T>, ImportError> {
    let file = buffers.file;
    let bad = |reason: String| {
        ImportError::new(
            file,
            Some(location.to_string()),
            ImportErrorKind::BadAccessor(reason),
        )
    };
    let n = match accessor.dimensions() {
        Dimensions::Scalar => 1,
        Dimensions::Vec2 => 2,
        Dimensions::Vec3 => 3,
        Dimensions::Vec4 => 4,
        d => return Err(bad(format!("a {d:?} accessor where a vector is needed"))),
    };
    let ct = accessor.data_type();
    let count = accessor.count();
    let total = (count as u64).saturating_mul(n as u64);
    // The count is checked against the bytes that hold the elements before anything of its
    // size is allocated: a count of 2^60 in a small file is an error, not an allocation.
    match accessor.view() {
        Some(view) => {
            let stride = view.stride().unwrap_or(n * ct.size());
            let len = buffers.view(&view)?.len();
            check_span(
                len,
                accessor.offset(),
                stride.max(n * ct.size()),
                count,
                n * ct.size(),
            )
            .map_err(&bad)?;
        }
        None if count as u64 > buffers.described => {
            return Err(bad(format!(
                "{count} elements without a bufferView (all zero but for sparse ones), more \
                 than the {} bytes of the glTF and its binary chunk describe",
                buffers.described
            )));
        }
        None => {}
    }
    let mut out = buffers
        .limits()
        .vec_with_capacity::<T>("glTF accessor", total)
        .map_err(|e| {
            ImportError::new(
                buffers.file(),
                Some(location.to_string()),
                ImportErrorKind::Limit(e),
            )
        })?;
    match accessor.view() {
        Some(view) => {
            let stride = view.stride().unwrap_or(n * ct.size());
            let bytes = buffers.view(&view)?;
            strided(
                bytes,
                accessor.offset(),
                stride,
                count,
                n,
                ct,
                &conv,
                &mut out,
            )
            .map_err(&bad)?;
        }
        None => out.resize(total as usize, conv(0.0)),
    }
    if let Some(sparse) = accessor.sparse() {
        let k = sparse.count();
        let indices = sparse.indices();
        let index_type = match indices.index_type() {
            gltf::accessor::sparse::IndexType::U8 => DataType::U8,
            gltf::accessor::sparse::IndexType::U16 => DataType::U16,
            gltf::accessor::sparse::IndexType::U32 => DataType::U32,
        };
        let mut at = Vec::new();
        let bytes = buffers.view(&indices.view())?;
        strided(
            bytes,
            indices.offset(),
            index_type.size(),
            k,
            1,
            index_type,
            &|x| x as usize,
            &mut at,
        )
        .map_err(|e| bad(format!("sparse indices: {e}")))?;
        let values = sparse.values();
        let mut subst = Vec::new();
        let bytes = buffers.view(&values.view())?;
        strided(
            bytes,
            values.offset(),
            n * ct.size(),
            k,
            n,
            ct,
            &conv,
            &mut subst,
        )
        .map_err(|e| bad(format!("sparse values: {e}")))?;
        for (j, &i) in at.iter().enumerate() {
            if i >= count {
                return Err(bad(format!(
                    "sparse index {i} (entry {j}) is past the accessor's {count} elements"
                )));
            }
            out[i * n..(i + 1) * n].copy_from_slice(&subst[j * n..(j + 1) * n]);
        }
    }
    Ok(out)
}

/// The value of a component as the glTF spec maps it to a float: normalized integers to
/// `[0, 1]` (unsigned) or `[-1, 1]` (signed, `max(c / (2^(b-1) - 1), -1)`), others as they are.
fn to_float(raw: f64, ct: DataType, normalized: bool) -> f64 {
    if !normalized {
        return raw;
    }
    match ct {
        DataType::U8 => raw / 255.0,
        DataType::I8 => (raw / 127.0).max(-1.0),
        DataType::U16 => raw / 65535.0,
        DataType::I16 => (raw / 32767.0).max(-1.0),
        DataType::U32 => raw / f64::from(u32::MAX),
        DataType::F32 => raw,
    }
}

/// What a float attribute may be stored as.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Storage {
    /// Any component type: floats as they are, integers as the spec maps them (normalized or
    /// not; `KHR_mesh_quantization` allows either for positions and texture coordinates).
    Any,
    /// Floats, or normalized unsigned bytes or shorts (`COLOR_n`).
    FloatOrUnorm,
}

/// The accessor's elements as `f32` components, `count * n` of them, where `n` (its
/// dimensions) must be one of `dims`.
pub(super) fn floats(
    buffers: &mut Buffers<'_>,
    accessor: &gltf::Accessor<'_>,
    location: &str,
    what: &str,
    dims: &[usize],
    storage: Storage,
) -> Result<(Vec<f32>, usize), ImportError> {
    let bad = |reason: String| {
        ImportError::new(
            buffers.file(),
            Some(location.to_string()),
            ImportErrorKind::BadAccessor(format!("{what}: {reason}")),
        )
    };
    let n = accessor.dimensions().multiplicity();
    if !dims.contains(&n) || matches!(accessor.dimensions(), Dimensions::Mat2) {
        return Err(bad(format!(
            "{:?} elements, expected {}",
            accessor.dimensions(),
            dims.iter()
                .map(|d| if *d == 1 {
                    "SCALAR".to_string()
                } else {
                    format!("VEC{d}")
                })
                .collect::<Vec<_>>()
                .join(" or ")
        )));
    }
    let (ct, normalized) = (accessor.data_type(), accessor.normalized());
    if storage == Storage::FloatOrUnorm
        && !(ct == DataType::F32 || (normalized && matches!(ct, DataType::U8 | DataType::U16)))
    {
        return Err(bad(format!(
            "{ct:?} components{}, expected floats or normalized unsigned bytes or shorts",
            if normalized { " (normalized)" } else { "" }
        )));
    }
    let values = read(buffers, accessor, location, |raw| {
        to_float(raw, ct, normalized) as f32
    })?;
    Ok((values, n))
}

/// The accessor's elements as vertex indices (scalars of unsigned bytes, shorts or ints).
pub(super) fn indices(
    buffers: &mut Buffers<'_>,
    accessor: &gltf::Accessor<'_>,
    location: &str,
) -> Result<Vec<u32>, ImportError> {
    let ct = accessor.data_type();
    if accessor.dimensions() != Dimensions::Scalar
        || !matches!(ct, DataType::U8 | DataType::U16 | DataType::U32)
    {
        return Err(ImportError::new(
            buffers.file(),
            Some(location.to_string()),
            ImportErrorKind::BadAccessor(format!(
                "indices: {:?} of {ct:?}, expected scalars of unsigned bytes, shorts or ints",
                accessor.dimensions()
            )),
        ));
    }
    // Unsigned integers of at most 32 bits: exact in f64 and in u32.
    read(buffers, accessor, location, |raw| raw as u32)
}

/// A URI whose scheme the importer refuses (`file:`, `http:`, ...), as a policy refusal.
pub(super) fn scheme_refused(
    what: &'static str,
    uri: &str,
    scheme: String,
    files: &Files,
) -> ImportErrorKind {
    ImportErrorKind::Access(Box::new(AccessError {
        what,
        reference: uri.chars().take(200).collect(),
        resolved: None,
        rule: AccessRule::Scheme(scheme),
        allowed: files.allowed().to_vec(),
    }))
}
