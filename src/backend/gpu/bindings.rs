//! The kernel's bindings, declared once: the WGSL `@group/@binding`
//! declarations are emitted from [`BINDINGS`] into the shader prelude, the
//! bind-group layout is built from it, and the host binds each buffer by
//! name. A reflection test (tests/it/shaders.rs) reads the composed kernel
//! back with naga and checks every binding's number, name, address space and
//! element type against this list.

/// How a binding is accessed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BindingKind {
    /// A uniform buffer.
    Uniform,
    /// A read-only storage buffer.
    ReadOnly,
    /// A read-write storage buffer.
    ReadWrite,
}

/// What one element of a binding is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Element {
    /// The job uniform ([`super::layout::Job`]), one value.
    Job,
    /// Member records ([`super::layout::Member`]).
    Member,
    /// Floats of the kernel's precision (`fp`).
    Float,
    /// 32-bit words.
    Word,
}

/// One binding of group 0.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Binding {
    /// The WGSL variable, and the host buffer's name.
    pub name: &'static str,
    /// How it is accessed.
    pub kind: BindingKind,
    /// Its elements.
    pub element: Element,
}

const fn binding(name: &'static str, kind: BindingKind, element: Element) -> Binding {
    Binding {
        name,
        kind,
        element,
    }
}

/// The kernel's bindings in order: entry i is `@group(0) @binding(i)`.
pub const BINDINGS: [Binding; 8] = [
    binding("job", BindingKind::Uniform, Element::Job),
    binding("members", BindingKind::ReadOnly, Element::Member),
    binding("states", BindingKind::ReadWrite, Element::Float),
    binding("max_abs", BindingKind::ReadWrite, Element::Float),
    binding("poincare", BindingKind::ReadWrite, Element::Float),
    binding("status", BindingKind::ReadWrite, Element::Word),
    binding("shadow", BindingKind::ReadWrite, Element::Float),
    binding("growth", BindingKind::ReadWrite, Element::Float),
];

/// The binding number of `name`; None if the kernel has no such binding.
pub fn index_of(name: &str) -> Option<u32> {
    BINDINGS
        .iter()
        .position(|b| b.name == name)
        .map(|i| i as u32)
}

impl Binding {
    /// Its WGSL declaration as binding `index` of group 0.
    pub fn wgsl(&self, index: usize) -> String {
        let space = match self.kind {
            BindingKind::Uniform => "uniform",
            BindingKind::ReadOnly => "storage, read",
            BindingKind::ReadWrite => "storage, read_write",
        };
        let ty = match self.element {
            Element::Job => "Job",
            Element::Member => "array<Member>",
            Element::Float => "array<fp>",
            Element::Word => "array<u32>",
        };
        format!(
            "@group(0) @binding({index}) var<{space}> {}: {ty};\n",
            self.name
        )
    }
}

/// Every binding's WGSL declaration, in order.
pub fn wgsl_declarations() -> String {
    BINDINGS
        .iter()
        .enumerate()
        .map(|(i, b)| b.wgsl(i))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_unique_and_found() {
        for (i, b) in BINDINGS.iter().enumerate() {
            assert_eq!(index_of(b.name), Some(i as u32), "{}", b.name);
        }
        assert_eq!(index_of("nothing"), None);
    }

    #[test]
    fn declarations_read_as_wgsl() {
        let d = wgsl_declarations();
        assert!(
            d.starts_with("@group(0) @binding(0) var<uniform> job: Job;\n"),
            "{d}"
        );
        assert!(d.contains("@group(0) @binding(5) var<storage, read_write> status: array<u32>;\n"));
        assert_eq!(d.lines().count(), BINDINGS.len());
    }
}
