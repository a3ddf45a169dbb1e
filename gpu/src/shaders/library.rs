//! The filters as WGSL libraries for a caller's own shaders: the exact path's
//! ([`exact_library`]) and the hardware path's ([`hardware_library`]).
//!
//! # Why generated
//! A library is the text of `common.wgsl` and of its shader (`exact.wgsl`, `hardware.wgsl`)
//! above that shader's "end of the filter library" line, with every top-level name prefixed
//! (`mc_` for the exact library, `mc_hw_` for the hardware one, so that one module can hold
//! both) and the bindings moved to the caller's group, plus a short API that only forwards to
//! those functions. So there is one copy of the filter math: a fragment the caller's shader
//! filters through `mc_sample_exact` runs the same operations as `fs_exact` and
//! `cs_sample_exact` (a port of [`meshcolors::filter::sample`]), one through `mc_sample_hardware`
//! those of `fs_hw`.

use alloc::collections::BTreeSet;
use alloc::format;
use alloc::string::String;

/// Binding of the dense colors (`array<vec4<f32>>`, storage, read) in [`exact_library`]'s group.
pub const EXACT_COLORS_BINDING: u32 = 0;
/// Binding of the face table (`array<FaceEntry>`, storage, read: [`crate::FaceEntry`]).
pub const EXACT_FACES_BINDING: u32 = 1;
/// Binding of the parameters (uniform, [`crate::ExactParams`]).
pub const EXACT_PARAMS_BINDING: u32 = 2;

/// Binding of the face frames (`array<FaceFrame>`, storage, read: [`meshcolors::layout::FaceFrame`])
/// in [`hardware_library`]'s group.
pub const HARDWARE_FRAMES_BINDING: u32 = 0;
/// Binding of the atlas: `texture_2d_array<f32>` (one layer per layout page), or
/// `texture_2d<f32>` for a single-page library; filterable float.
pub const HARDWARE_ATLAS_BINDING: u32 = 1;
/// Binding of the sampler (filtering; nearest for [`meshcolors::Filter::Nearest`], else linear;
/// clamp to edge; mipmap filter nearest).
pub const HARDWARE_SAMPLER_BINDING: u32 = 2;
/// Binding of the parameters (uniform, [`crate::HwParams`]).
pub const HARDWARE_PARAMS_BINDING: u32 = 3;

/// The line of a shader that ends the part shared with its library.
const LIBRARY_END: &str = "// ---- end of the filter library";

/// The shaders alone (without `common.wgsl`, which a library takes from its own file).
const EXACT_SOURCE: &str = include_str!("exact.wgsl");
const HARDWARE_SOURCE: &str = include_str!("hardware.wgsl");

/// The exact library's hand-written API: names and guards only, every computation is the
/// shared text's.
const API: &str = "
// ---- API ----

// Filters, as `mc_sample_exact_with` takes them (`meshcolors_gpu::filter_code`).
const MC_NEAREST: u32 = 0u;
const MC_LINEAR: u32 = 1u;
const MC_TRILINEAR: u32 = 2u;

// Faces uploaded.
fn mc_face_count() -> u32 {
    return mc_params.face_count;
}

// A face id clamped to the faces uploaded, as `fs_exact` clamps it.
fn mc_valid_face(face: u32) -> u32 {
    return min(face, mc_params.face_count - 1u);
}

// The exact filter of `face` at barycentrics `bary` and level of detail `lod`, with filter
// `mode` (MC_NEAREST, MC_LINEAR, MC_TRILINEAR). Any control flow (no derivatives).
fn mc_sample_exact_with(face: u32, bary: vec3<f32>, lod: f32, mode: u32) -> vec4<f32> {
    return mc_filter_exact(mc_valid_face(face), bary, lod, mode);
}

// `mc_sample_exact_with` with the filter of the bind group.
fn mc_sample_exact(face: u32, bary: vec3<f32>, lod: f32) -> vec4<f32> {
    return mc_sample_exact_with(face, bary, lod, mc_params.mode);
}

// The level of detail of a footprint: `bary_dx`, `bary_dy` are the screen derivatives of the
// barycentrics (only b1 and b2 are read), as `meshcolors::filter::lod_from_footprint`.
fn mc_lod(face: u32, bary_dx: vec3<f32>, bary_dy: vec3<f32>) -> f32 {
    return mc_footprint_lod(mc_valid_face(face), bary_dx.yz, bary_dy.yz);
}

// `mc_lod` of the fine derivatives of `bary`, as `fs_exact` takes them. Fragment stage,
// uniform control flow.
fn mc_fragment_lod(face: u32, bary: vec3<f32>) -> f32 {
    return mc_lod(face, dpdxFine(bary), dpdyFine(bary));
}
";

/// The exact filter as a WGSL library to prepend to (or concatenate with) a caller's own
/// shader, its three bindings in bind group `group`. WGSL wants directives (`enable`,
/// `requires`, `diagnostic`) before any declaration: a shader with some puts them first, then
/// the library, then the rest.
///
/// # Contents
/// No entry points; every name it declares begins with `mc_` or `MC_` (reserve those). API:
/// - `mc_sample_exact(face: u32, bary: vec3<f32>, lod: f32) -> vec4<f32>`: the filter the
///   bind group was built with (its uniform's mode);
/// - `mc_sample_exact_with(face, bary, lod, mode: u32)`: `mode` one of `MC_NEAREST`,
///   `MC_LINEAR`, `MC_TRILINEAR`;
/// - `mc_lod(face, bary_dx: vec3<f32>, bary_dy: vec3<f32>) -> f32`: the lod of a footprint
///   from the screen derivatives of the barycentrics, [`meshcolors::filter::lod_from_footprint`];
/// - `mc_fragment_lod(face, bary) -> f32`: `mc_lod` of `dpdxFine`/`dpdyFine` of `bary`
///   (fragment stage, uniform control flow), what the built-in renderer's `fs_exact` uses;
/// - `mc_face_count() -> u32`.
///
/// # Contract
/// - For a face below `mc_face_count()`, barycentrics with a positive weight and a finite
///   `lod`, `mc_sample_exact_with` gives the bits of `fs_exact` and `cs_sample_exact` for the
///   same query on the same device (the same text): [`meshcolors::filter::sample`]'s bits where
///   that path has them (on lavapipe, every query tested).
/// - A face id out of range is clamped to the last face (as `fs_exact` does), never read
///   outside the buffers. WGSL may assume no infinities: pass finite lods (any lod below 0
///   or above the face's level selects as the bound does).
/// - Bound without the coarser levels (the uniform's `mips` 0), every query reads its face's
///   finest level: a shader cannot refuse, as the samplers do.
///
/// # Bindings of group `group`
/// [`EXACT_COLORS_BINDING`], [`EXACT_FACES_BINDING`], [`EXACT_PARAMS_BINDING`]: the buffers of
/// [`crate::DenseLattice`] and [`crate::ExactParams`] (whose `count` is unused).
pub fn exact_library(group: u32) -> String {
    let title = format!(
        "// meshcolors exact filter library (`meshcolors_gpu::shaders::exact_library({group})`):\n\
         // generated from the crate's common.wgsl and exact.wgsl; every name begins mc_ / MC_.\n\n"
    );
    assemble(&shared_text(EXACT_SOURCE), exact_name, group, &title, API)
}

/// The hardware library's hand-written API, as [`API`] is the exact one's.
const HARDWARE_API: &str = "
// ---- API ----

// Faces uploaded.
fn mc_hardware_face_count() -> u32 {
    return mc_hw_params.face_count;
}

// A face id clamped to the faces uploaded, as `fs_hw` clamps it.
fn mc_hardware_valid_face(face: u32) -> u32 {
    return min(face, mc_hw_params.face_count - 1u);
}

// The hardware filter (the bind group's) of `face` at `coord`, the interpolated 4D coordinate
// of its corners (u0.xy, delta.zw: `TextureLayout::corner_coords`), and level of detail `lod`.
// Any control flow (no derivatives).
fn mc_sample_hardware(face: u32, coord: vec4<f32>, lod: f32) -> vec4<f32> {
    return mc_hw_sample_coord(mc_hardware_valid_face(face), coord, lod, mc_hw_params.mode);
}

// The same filter at barycentrics `bary` (what `cs_sample_hw` computes). Any control flow.
fn mc_sample_hardware_bary(face: u32, bary: vec3<f32>, lod: f32) -> vec4<f32> {
    return mc_hw_sample_bary(mc_hardware_valid_face(face), bary, lod, mc_hw_params.mode);
}

// The level of detail of a footprint: `coord_dx`, `coord_dy` are the screen derivatives of the
// 4D coordinate (only u0, xy, is read), as `meshcolors::filter::lod_from_footprint`.
fn mc_hardware_lod(face: u32, coord_dx: vec4<f32>, coord_dy: vec4<f32>) -> f32 {
    return mc_hw_coord_lod(mc_hardware_valid_face(face), coord_dx.xy, coord_dy.xy);
}

// `mc_hardware_lod` of the fine derivatives of `coord`, as `fs_hw` takes them. Fragment stage,
// uniform control flow.
fn mc_hardware_fragment_lod(face: u32, coord: vec4<f32>) -> f32 {
    return mc_hw_fragment_lod(mc_hardware_valid_face(face), coord);
}
";

/// The hardware filter as a WGSL library to prepend to (or concatenate with) a caller's own
/// shader, its four bindings in bind group `group`; `single_page` binds the atlas as a
/// `texture_2d<f32>` (a layout of one page, as [`super::hardware_single_page`] does, which
/// wgpu's GL backend needs) instead of a `texture_2d_array<f32>`. Directives first, as for
/// [`exact_library`].
///
/// # Contents
/// No entry points; every name it declares begins with `mc_hw_`, `mc_hardware_` or
/// `mc_sample_hardware` (so it can share a module with [`exact_library`], at another group).
/// API:
/// - `mc_sample_hardware(face: u32, coord: vec4<f32>, lod: f32) -> vec4<f32>`: the filter the
///   bind group was built with at the interpolated 4D coordinate of the face's corners
///   ([`meshcolors::layout::TextureLayout::corner_coords`], a vertex attribute);
/// - `mc_sample_hardware_bary(face, bary: vec3<f32>, lod) -> vec4<f32>`: the same filter at
///   barycentrics (the compute path's `cs_sample_hw`);
/// - `mc_hardware_lod(face, coord_dx: vec4<f32>, coord_dy: vec4<f32>) -> f32`: the lod of a
///   footprint from the screen derivatives of the 4D coordinate,
///   [`meshcolors::filter::lod_from_footprint`];
/// - `mc_hardware_fragment_lod(face, coord) -> f32`: `mc_hardware_lod` of
///   `dpdxFine`/`dpdyFine` of `coord` (fragment stage, uniform control flow), what the
///   built-in renderer's `fs_hw` uses;
/// - `mc_hardware_face_count() -> u32`.
///
/// # Contract
/// - For a face below `mc_hardware_face_count()` and a finite `lod`,
///   `mc_sample_hardware` gives the bits of `fs_hw` for the same fragment input on the same
///   device (the same text), and `mc_sample_hardware_bary` those of `cs_sample_hw` for a
///   validated query. The filter is the bind group's: its sampler (nearest or linear) and its
///   uniform's mode go together, so there is no per-call filter.
/// - A face id out of range is clamped to the last face (as `fs_hw` does), never read outside
///   the buffers. Pass finite lods.
/// - Bound without the coarser levels (the uniform's `mips` 0), every query reads its face's
///   finest level.
///
/// # Bindings of group `group`
/// [`HARDWARE_FRAMES_BINDING`], [`HARDWARE_ATLAS_BINDING`], [`HARDWARE_SAMPLER_BINDING`],
/// [`HARDWARE_PARAMS_BINDING`]: the layout's frames, its texture (a
/// [`crate::HardwarePlan`]), a sampler and [`crate::HwParams`] (whose `count` is
/// unused).
pub fn hardware_library(group: u32, single_page: bool) -> String {
    let mut shared = shared_text(HARDWARE_SOURCE);
    if single_page {
        shared = super::single_page(&shared);
    }
    let title = format!(
        "// meshcolors hardware filter library \
         (`meshcolors_gpu::shaders::hardware_library({group}, {single_page})`):\n\
         // generated from the crate's common.wgsl and hardware.wgsl; every name begins mc_.\n\n"
    );
    assemble(&shared, hardware_name, group, &title, HARDWARE_API)
}

/// `common.wgsl` and the part of `source` above its [`LIBRARY_END`] line, without either
/// file's header comment.
fn shared_text(source: &str) -> String {
    let end = source
        .find(LIBRARY_END)
        .expect("the shader marks the end of its library part");
    let common = skip_header(include_str!("common.wgsl"));
    format!("{common}\n{}", skip_header(&source[..end]))
}

/// `title`, then `shared` with its top-level names renamed by `name` and its bindings moved
/// to `group`, then `api`.
fn assemble(shared: &str, name: fn(&str) -> String, group: u32, title: &str, api: &str) -> String {
    let names = top_level_names(shared);
    let renamed = rename(shared, &names, name);
    let grouped = renamed.replace("@group(0)", &format!("@group({group})"));
    format!("{title}{grouped}{api}")
}

/// `text` without its opening comment block (the file's own header, which describes entry
/// points and bindings that the library does not have).
fn skip_header(text: &str) -> &str {
    let mut rest = text;
    while let Some(line) = rest.lines().next() {
        let t = line.trim();
        if !(t.is_empty() || t.starts_with("//")) {
            break;
        }
        rest = rest[line.len()..].strip_prefix('\n').unwrap_or("");
    }
    rest
}

/// A piece of WGSL: a comment to the end of its line, an identifier, or anything else (one
/// character, or a whole number literal so that `0x1p64f` is not read as `0x1` and `p64f`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Token<'a> {
    Comment(&'a str),
    Ident(&'a str),
    Other(&'a str),
}

fn tokens(text: &str) -> impl Iterator<Item = Token<'_>> {
    let mut rest = text;
    core::iter::from_fn(move || {
        let c = rest.chars().next()?;
        let word = |extra: char| {
            rest.find(|d: char| !(d.is_ascii_alphanumeric() || d == '_' || d == extra))
                .unwrap_or(rest.len())
        };
        let (t, r) = if rest.starts_with("//") {
            rest.split_at(rest.find('\n').unwrap_or(rest.len()))
        } else if c.is_ascii_digit() {
            // `1.5e3`, `0x1p64f`: the whole literal (`e-3`'s sign comes as its own token).
            rest.split_at(word('.'))
        } else if c.is_ascii_alphabetic() || c == '_' {
            rest.split_at(word('_'))
        } else {
            rest.split_at(c.len_utf8())
        };
        rest = r;
        Some(if t.starts_with("//") {
            Token::Comment(t)
        } else if c.is_ascii_alphabetic() || c == '_' {
            Token::Ident(t)
        } else {
            Token::Other(t)
        })
    })
}

/// The names declared at the top level of `text` (`fn`, `struct`, `var`, `const`, `alias`,
/// `override`): what the library renames. Locals, parameters and members are not top level.
fn top_level_names(text: &str) -> BTreeSet<&str> {
    let mut names = BTreeSet::new();
    let mut depth = 0u32;
    let mut angle = 0u32;
    let mut want_name = false;
    for t in tokens(text) {
        match t {
            Token::Comment(_) => {}
            Token::Other(s) if s.trim().is_empty() => {}
            Token::Other("{") => depth += 1,
            Token::Other("}") => depth = depth.saturating_sub(1),
            // `var<storage, read> name`: the address space comes before the name.
            Token::Other("<") if want_name => angle += 1,
            Token::Other(">") if want_name => angle = angle.saturating_sub(1),
            Token::Ident(id) if want_name && angle == 0 => {
                names.insert(id);
                want_name = false;
            }
            Token::Ident("fn" | "struct" | "var" | "const" | "alias" | "override")
                if depth == 0 =>
            {
                want_name = true;
            }
            _ => {}
        }
    }
    names
}

/// The exact library's name for a shared top-level name: `mc_` and the name, except the
/// four-argument `sample_exact`, whose `mc_` name is the API's three-argument function.
fn exact_name(name: &str) -> String {
    match name {
        "sample_exact" => "mc_filter_exact".into(),
        n => format!("mc_{n}"),
    }
}

/// The hardware library's name for a shared top-level name: `mc_hw_` and the name.
fn hardware_name(name: &str) -> String {
    format!("mc_hw_{name}")
}

/// `text` with every identifier in `names` renamed by `name`, except after a `.` (a member,
/// which is never a top-level name) and in comments.
fn rename(text: &str, names: &BTreeSet<&str>, name: fn(&str) -> String) -> String {
    let mut out = String::with_capacity(text.len() + text.len() / 8);
    let mut after_dot = false;
    for t in tokens(text) {
        match t {
            Token::Ident(id) if !after_dot && names.contains(id) => out.push_str(&name(id)),
            Token::Comment(s) | Token::Ident(s) | Token::Other(s) => out.push_str(s),
        }
        after_dot = t == Token::Other(".");
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use alloc::vec::Vec;

    #[test]
    fn tokens_keep_the_text_and_split_members_and_numbers() {
        let s = "a.b_c + 0x1p64f*x1 // c.d\nv.x";
        let ts: Vec<Token> = tokens(s).collect();
        let joined: String = ts
            .iter()
            .map(|t| match t {
                Token::Comment(s) | Token::Ident(s) | Token::Other(s) => *s,
            })
            .collect();
        assert_eq!(joined, s);
        let ids: Vec<&str> = ts
            .iter()
            .filter_map(|t| match t {
                Token::Ident(s) => Some(*s),
                _ => None,
            })
            .collect();
        assert_eq!(ids, ["a", "b_c", "x1", "v", "x"]);
        assert!(ts.contains(&Token::Other("0x1p64f")));
        assert!(ts.contains(&Token::Comment("// c.d")));
    }

    #[test]
    fn only_top_level_declarations_are_renamed() {
        let s = "struct S { a: u32, }\n@group(0) @binding(0) var<storage, read> buf: array<S>;\n\
                 fn f(a: u32) -> u32 { var x = buf[a].a; let f2 = f3(); return x; }\n\
                 const K: u32 = 1u;";
        let names = top_level_names(s);
        assert_eq!(
            names.into_iter().collect::<Vec<_>>(),
            ["K", "S", "buf", "f"]
        );
        let r = rename(s, &top_level_names(s), exact_name);
        assert!(r.contains("struct mc_S { a: u32, }"), "{r}");
        assert!(r.contains("var<storage, read> mc_buf: array<mc_S>;"), "{r}");
        assert!(r.contains("fn mc_f(a: u32)"), "{r}");
        assert!(r.contains("var x = mc_buf[a].a; let f2 = f3();"), "{r}");
        assert!(r.contains("const mc_K"), "{r}");
    }

    #[test]
    fn the_library_declares_only_prefixed_names_and_no_entry_point() {
        let lib = exact_library(3);
        for name in top_level_names(&lib) {
            assert!(
                name.starts_with("mc_") || name.starts_with("MC_"),
                "unprefixed {name}"
            );
        }
        for stage in ["@compute", "@vertex", "@fragment", "@builtin", "@location"] {
            assert!(!lib.contains(stage), "{stage} in the library");
        }
        assert!(!lib.contains("@group(0)"));
        for (binding, name) in [
            (
                EXACT_COLORS_BINDING,
                "var<storage, read> mc_colors: array<vec4<f32>>;",
            ),
            (
                EXACT_FACES_BINDING,
                "var<storage, read> mc_faces: array<mc_FaceEntry>;",
            ),
            (EXACT_PARAMS_BINDING, "var<uniform> mc_params: mc_Params;"),
        ] {
            let decl = format!("@group(3) @binding({binding}) {name}");
            assert_eq!(lib.matches(&decl).count(), 1, "{decl}");
        }
        assert_eq!(lib.matches("@group(").count(), 3);
    }

    #[test]
    fn the_library_is_the_shaders_own_text() {
        // Every function body of the filter is the renamed text of exact.wgsl (one copy of the
        // math): check the two at the heart of it line for line.
        let lib = exact_library(0);
        let exact = super::super::EXACT;
        let names = top_level_names(exact);
        for f in [
            "fn locate(",
            "fn level_color(",
            "fn select_levels(",
            "fn footprint_lod(",
        ] {
            let at = exact.find(f).unwrap();
            let body = &exact[at..at + exact[at..].find("\n}\n").unwrap()];
            assert!(
                lib.contains(&rename(body, &names, exact_name)),
                "{f} differs"
            );
        }
    }

    #[test]
    fn the_hardware_library_declares_only_its_prefixes_and_binds_the_callers_group() {
        for single_page in [false, true] {
            let lib = hardware_library(2, single_page);
            for name in top_level_names(&lib) {
                assert!(
                    ["mc_hw_", "mc_hardware_", "mc_sample_hardware"]
                        .iter()
                        .any(|p| name.starts_with(p)),
                    "unprefixed {name}"
                );
            }
            for stage in ["@compute", "@vertex", "@fragment", "@builtin", "@location"] {
                assert!(!lib.contains(stage), "{stage} in the library");
            }
            let atlas = if single_page {
                "var mc_hw_atlas: texture_2d<f32>;"
            } else {
                "var mc_hw_atlas: texture_2d_array<f32>;"
            };
            for (binding, name) in [
                (
                    HARDWARE_FRAMES_BINDING,
                    "var<storage, read> mc_hw_frames: array<mc_hw_FaceFrame>;",
                ),
                (HARDWARE_ATLAS_BINDING, atlas),
                (HARDWARE_SAMPLER_BINDING, "var mc_hw_samp: sampler;"),
                (
                    HARDWARE_PARAMS_BINDING,
                    "var<uniform> mc_hw_params: mc_hw_HwParams;",
                ),
            ] {
                let decl = format!("@group(2) @binding({binding}) {name}");
                assert_eq!(lib.matches(&decl).count(), 1, "{decl}");
            }
            assert_eq!(lib.matches("@group(").count(), 4);
            assert_eq!(lib.contains("f.page"), !single_page);
        }
        // No name in common with the exact library: one module can include both.
        let exact = exact_library(0);
        let hw = hardware_library(1, false);
        let (a, b) = (top_level_names(&exact), top_level_names(&hw));
        assert_eq!(a.intersection(&b).count(), 0);
    }

    #[test]
    fn the_hardware_library_is_the_shaders_own_text() {
        let lib = hardware_library(0, false);
        let hw = super::super::HARDWARE;
        let names = top_level_names(hw);
        for f in [
            "fn lookup(",
            "fn query_uv(",
            "fn level_blend(",
            "fn sample_bary(",
            "fn coord_uv(",
            "fn sample_coord(",
            "fn coord_lod(",
            "fn fragment_lod(",
        ] {
            let at = hw.find(f).unwrap();
            let body = &hw[at..at + hw[at..].find("\n}\n").unwrap()];
            assert!(
                lib.contains(&rename(body, &names, hardware_name)),
                "{f} differs"
            );
        }
        // The entry points filter through those functions (one copy of the math), each
        // fragment entry and its `_bits` twin through one body.
        for (entry, call) in [
            ("fn cs_sample_hw(", "sample_bary(q.face"),
            (
                "fn hw_color(",
                "sample_coord(face, v.coord, fragment_lod(face, v.coord)",
            ),
            ("fn hw_face(", "fragment_lod(face, v.coord)"),
            ("fn hw_aniso_color(", "coord_lod(face, dx, dy)"),
            ("fn fs_hw(", "return hw_color(v);"),
            ("fn fs_hw_bits(", "bitcast<vec4<u32>>(hw_color(v))"),
            ("fn fs_hw_face(", "return hw_face(v);"),
            ("fn fs_hw_face_bits(", "bitcast<vec4<u32>>(hw_face(v))"),
            ("fn fs_hw_aniso(", "return hw_aniso_color(v);"),
            (
                "fn fs_hw_aniso_bits(",
                "bitcast<vec4<u32>>(hw_aniso_color(v))",
            ),
            ("fn fs_hw_query(", "return v.coord;"),
            ("fn fs_hw_query_bits(", "bitcast<vec4<u32>>(v.coord)"),
        ] {
            let at = hw.find(entry).unwrap();
            let body = &hw[at..at + hw[at..].find("\n}\n").unwrap()];
            assert!(body.contains(call), "{entry} does not call {call}");
        }
    }
}
