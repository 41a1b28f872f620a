//! The WGSL sources, how they are put together, and their checks with naga.
//!
//! WGSL has no `#include`: the shader handed to the device is the generated
//! layout ([`super::layout::wgsl_layout`]) followed by the files of
//! [`SHADER_FILES`] in order, each of which may use what comes before it.
//! [`validate_all`] parses and validates every file with naga together with
//! what it depends on, and reports each failure with the file and line where
//! it lies; [`check_layout`] compares the offsets and sizes naga gives every
//! shared struct with the Rust ones; [`bindings`] reads the resource bindings
//! the shader declares, from which the host builds its bind-group layout.

use std::fmt::Write as _;

use super::layout;

/// One WGSL file of `shaders/`.
#[derive(Clone, Copy, Debug)]
pub struct ShaderFile {
    /// Path relative to the repository root.
    pub path: &'static str,
    pub source: &'static str,
}

macro_rules! shader_files {
    ($($path:literal),* $(,)?) => {
        /// The shader files after the generated layout, in composition order.
        pub static SHADER_FILES: &[ShaderFile] = &[
            $( ShaderFile { path: $path, source: include_str!(concat!("../../../", $path)) }, )*
        ];
    };
}

shader_files!(
    "shaders/shared/real.wgsl",
    "shaders/cycle.wgsl",
    "shaders/driver.wgsl",
    "shaders/road.wgsl",
    "shaders/tire_forces.wgsl",
    "shaders/driveline.wgsl",
    "shaders/powertrain.wgsl",
    "shaders/metrics.wgsl",
    "shaders/step.wgsl",
);

/// Path of the checked-in copy of the generated layout.
pub const LAYOUT_PATH: &str = "shaders/shared/layout.wgsl";
/// The entry point of the `step` kernel.
pub const ENTRY_POINT: &str = "main";

/// Which file (and line in it) a line of a composed shader came from.
#[derive(Clone, Debug)]
struct Part {
    path: &'static str,
    first_line: usize,
    lines: usize,
}

/// A shader put together from parts, with the map back to the files.
#[derive(Clone, Debug)]
pub struct Composed {
    pub source: String,
    parts: Vec<Part>,
}

impl Composed {
    fn new(files: &[ShaderFile]) -> Self {
        let mut source = String::new();
        let mut parts = Vec::new();
        let mut line = 1;
        let layout = layout::wgsl_layout();
        for (path, text) in std::iter::once((LAYOUT_PATH, layout.as_str()))
            .chain(files.iter().map(|f| (f.path, f.source)))
        {
            let n = text.lines().count();
            parts.push(Part {
                path,
                first_line: line,
                lines: n,
            });
            for l in text.lines() {
                source.push_str(l);
                source.push('\n');
            }
            line += n;
        }
        Composed { source, parts }
    }

    /// The layout followed by `files` (e.g. to check a variant of a shader).
    pub fn from_files(files: &[ShaderFile]) -> Self {
        Self::new(files)
    }

    /// `file:line` of a line (1-based) of the composed source.
    pub fn locate(&self, line: usize) -> String {
        for p in &self.parts {
            if line >= p.first_line && line < p.first_line + p.lines {
                return format!("{}:{}", p.path, line - p.first_line + 1);
            }
        }
        format!("<composed>:{line}")
    }

    /// The composed-source line of a byte offset.
    fn line_of(&self, offset: usize) -> usize {
        self.source[..offset.min(self.source.len())]
            .bytes()
            .filter(|&b| b == b'\n')
            .count()
            + 1
    }

    /// Rewrite `wgsl:LINE:COL` locations in a naga message to `file:line`.
    fn relocate(&self, spans: &[naga::Span], message: String) -> String {
        let mut out = message;
        let mut locs = String::new();
        for s in spans {
            if let Some(r) = s.to_range() {
                let _ = write!(locs, " at {}", self.locate(self.line_of(r.start)));
            }
        }
        if !locs.is_empty() {
            out.push_str("\n  (");
            out.push_str(locs.trim_start());
            out.push(')');
        }
        out
    }
}

/// The whole shader the device compiles.
pub fn composed() -> Composed {
    Composed::new(SHADER_FILES)
}

/// Parse and validate a composed shader; the error names the file and line.
pub fn parse_and_validate(c: &Composed) -> Result<(naga::Module, naga::valid::ModuleInfo), String> {
    let module = naga::front::wgsl::parse_str(&c.source).map_err(|e| {
        let spans: Vec<naga::Span> = e.labels().map(|(s, _)| s).collect();
        c.relocate(&spans, e.emit_to_string(&c.source))
    })?;
    let info = naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::empty(),
    )
    .validate(&module)
    .map_err(|e| {
        let spans: Vec<naga::Span> = e.spans().map(|(s, _)| *s).collect();
        c.relocate(&spans, e.emit_to_string(&c.source))
    })?;
    Ok((module, info))
}

/// The pipeline-overridable constant that says whether a chunk holds user
/// tables (shaders/powertrain.wgsl; the host compiles the kernel both ways).
pub const USER_TABLES_OVERRIDE: &str = "USER_TABLES";

/// Translate a validated module to SPIR-V, as wgpu does for Vulkan, once
/// for each value of the overridable constants the host compiles it with
/// (`USER_TABLES` false and true; a module without it once). naga's writer
/// has internal errors that validation does not catch (it panics on some
/// pointer arguments); they are turned into an error here.
pub fn write_spirv(module: &naga::Module, info: &naga::valid::ModuleInfo) -> Result<(), String> {
    let has_override = module
        .overrides
        .iter()
        .any(|(_, o)| o.name.as_deref() == Some(USER_TABLES_OVERRIDE));
    let values: &[bool] = if has_override {
        &[false, true]
    } else {
        &[true]
    };
    for &user_tables in values {
        let mut constants = naga::back::PipelineConstants::default();
        if has_override {
            constants.insert(
                USER_TABLES_OVERRIDE.into(),
                f64::from(u8::from(user_tables)),
            );
        }
        let (m, i) =
            naga::back::pipeline_constants::process_overrides(module, info, None, &constants)
                .map_err(|e| format!("{USER_TABLES_OVERRIDE} = {user_tables}: {e}"))?;
        write_spirv_once(&m, &i)
            .map_err(|e| format!("{USER_TABLES_OVERRIDE} = {user_tables}: {e}"))?;
    }
    Ok(())
}

fn write_spirv_once(module: &naga::Module, info: &naga::valid::ModuleInfo) -> Result<(), String> {
    let opts = naga::back::spv::Options::default();
    match std::panic::catch_unwind(|| naga::back::spv::write_vec(module, info, &opts, None)) {
        Ok(Ok(_)) => Ok(()),
        Ok(Err(e)) => Err(format!("SPIR-V translation failed: {e}")),
        Err(p) => Err(format!(
            "naga's SPIR-V writer panicked: {}",
            p.downcast_ref::<String>()
                .map(String::as_str)
                .or_else(|| p.downcast_ref::<&str>().copied())
                .unwrap_or("(no message)")
        )),
    }
}

/// Validate every shader file with what it depends on (the layout and the
/// files before it), and translate it to SPIR-V. Returns one `(file, error)`
/// per failing file.
pub fn validate_all() -> Vec<(&'static str, String)> {
    let mut failures = Vec::new();
    for n in 1..=SHADER_FILES.len() {
        let c = Composed::new(&SHADER_FILES[..n]);
        match parse_and_validate(&c) {
            Ok((module, info)) => {
                if let Err(e) = write_spirv(&module, &info) {
                    failures.push((SHADER_FILES[n - 1].path, e));
                }
            }
            Err(e) => failures.push((SHADER_FILES[n - 1].path, e)),
        }
    }
    if failures.is_empty() {
        // The layout on its own, too (it is the first part of every shader).
        if let Err(e) = parse_and_validate(&Composed::new(&[])) {
            failures.push((LAYOUT_PATH, e));
        }
    }
    failures
}

/// Compare every shared struct as naga lays it out in the composed shader
/// with the Rust struct: member names, order, offsets, sizes, struct size and
/// alignment. Returns every mismatch found.
pub fn check_layout(module: &naga::Module) -> Vec<String> {
    let mut layouter = naga::proc::Layouter::default();
    let mut problems = Vec::new();
    if let Err(e) = layouter.update(module.to_ctx()) {
        problems.push(format!("naga could not lay out the module: {e}"));
        return problems;
    }
    for s in layout::structs() {
        let found = module
            .types
            .iter()
            .find(|(_, t)| t.name.as_deref() == Some(s.name));
        let Some((handle, ty)) = found else {
            problems.push(format!("struct {} is not in the WGSL", s.name));
            continue;
        };
        let naga::TypeInner::Struct { members, span } = &ty.inner else {
            problems.push(format!("{} is not a struct in the WGSL", s.name));
            continue;
        };
        if *span as usize != s.size {
            problems.push(format!(
                "{}: WGSL size {} bytes, Rust size_of {}",
                s.name, span, s.size
            ));
        }
        let align = layouter[handle].alignment.round_up(1) as usize;
        if align != s.align {
            problems.push(format!(
                "{}: WGSL alignment {}, Rust align_of {}",
                s.name, align, s.align
            ));
        }
        if members.len() != s.members.len() {
            problems.push(format!(
                "{}: WGSL has {} members, Rust {}",
                s.name,
                members.len(),
                s.members.len()
            ));
        }
        for (w, r) in members.iter().zip(&s.members) {
            let wname = w.name.as_deref().unwrap_or("?");
            let wsize = layouter[w.ty].size as usize;
            if wname != r.name || w.offset as usize != r.offset || wsize != r.size {
                problems.push(format!(
                    "{}.{}: WGSL `{}` at offset {} size {}, Rust `{}` at offset {} size {}",
                    s.name, r.name, wname, w.offset, wsize, r.name, r.offset, r.size
                ));
            }
            if let naga::TypeInner::Vector {
                size: naga::VectorSize::Tri,
                ..
            } = module.types[w.ty].inner
            {
                problems.push(format!(
                    "{}.{} is a vec3 (16-byte aligned, 12 bytes long): use scalars",
                    s.name, wname
                ));
            }
        }
    }
    problems
}

/// How the shader reads a bound buffer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BindingKind {
    /// A storage buffer (read-only or read-write).
    Storage { read_only: bool },
    /// A uniform buffer of this many bytes.
    Uniform { size: u64 },
}

/// One resource binding the shader declares (`@group(0) @binding(N) var<…> name`).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Binding {
    /// The WGSL variable's name: the host binds the buffer of the same name.
    pub name: String,
    pub binding: u32,
    pub kind: BindingKind,
}

/// The buffer bindings of a validated module, in binding order: the single
/// source of the bind-group layout (everything must be in group 0; anything
/// other than a storage or uniform buffer is an error).
pub fn bindings(module: &naga::Module) -> Result<Vec<Binding>, String> {
    let mut layouter = naga::proc::Layouter::default();
    layouter
        .update(module.to_ctx())
        .map_err(|e| format!("naga could not lay out the module: {e}"))?;
    let mut out = Vec::new();
    for (_, var) in module.global_variables.iter() {
        let Some(rb) = &var.binding else { continue };
        let name = var.name.clone().unwrap_or_default();
        if rb.group != 0 {
            return Err(format!(
                "`{name}` is bound in group {}: the host binds group 0 only",
                rb.group
            ));
        }
        let kind = match var.space {
            naga::AddressSpace::Storage { access } => BindingKind::Storage {
                read_only: !access.contains(naga::StorageAccess::STORE),
            },
            naga::AddressSpace::Uniform => BindingKind::Uniform {
                size: u64::from(layouter[var.ty].size),
            },
            other => return Err(format!("`{name}` is a {other:?} binding: not a buffer")),
        };
        out.push(Binding {
            name,
            binding: rb.binding,
            kind,
        });
    }
    out.sort_by_key(|b| b.binding);
    Ok(out)
}

/// The workgroup size the WGSL declares for the entry point.
pub fn workgroup_size(module: &naga::Module) -> Option<[u32; 3]> {
    module
        .entry_points
        .iter()
        .find(|e| e.name == ENTRY_POINT)
        .map(|e| e.workgroup_size)
}
