//! The kernels' bindings, declared once: the WGSL `@group/@binding`
//! declarations are emitted from [`BINDINGS`] (the ensemble kernel) and
//! [`RIDE_BINDINGS`] (the ride kernel) into the shader preludes, the
//! bind-group layouts are built from them, and the host binds each buffer by
//! name. A reflection test (tests/it/shaders.rs) reads each composed kernel
//! back with naga and checks every binding's number, name, address space and
//! element type against its list.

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
    /// The ride job uniform ([`super::ride_layout::RideJob`]), one value.
    RideJob,
    /// Ride records ([`super::ride_layout::Ride`]).
    Ride,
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

/// The ride kernel's bindings in order (`shaders/ride.wgsl`): the vehicle
/// and ride records, the sampled surfaces' heights, the ISO 2631-1
/// biquads' coefficients, and the states, meters and words it keeps.
pub const RIDE_BINDINGS: [Binding; 8] = [
    binding("job", BindingKind::Uniform, Element::RideJob),
    binding("members", BindingKind::ReadOnly, Element::Member),
    binding("rides", BindingKind::ReadOnly, Element::Ride),
    binding("profile", BindingKind::ReadOnly, Element::Float),
    binding("coeffs", BindingKind::ReadOnly, Element::Float),
    binding("states", BindingKind::ReadWrite, Element::Float),
    binding("meter", BindingKind::ReadWrite, Element::Float),
    binding("words", BindingKind::ReadWrite, Element::Word),
];

/// The binding number of `name` in the ensemble kernel; None if it has no
/// such binding.
pub fn index_of(name: &str) -> Option<u32> {
    index_in(&BINDINGS, name)
}

/// The binding number of `name` in `list`.
pub fn index_in(list: &[Binding], name: &str) -> Option<u32> {
    list.iter().position(|b| b.name == name).map(|i| i as u32)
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
            Element::RideJob => "RideJob",
            Element::Ride => "array<Ride>",
            Element::Float => "array<fp>",
            Element::Word => "array<u32>",
        };
        format!(
            "@group(0) @binding({index}) var<{space}> {}: {ty};\n",
            self.name
        )
    }
}

/// Every ensemble-kernel binding's WGSL declaration, in order.
pub fn wgsl_declarations() -> String {
    wgsl_declarations_of(&BINDINGS)
}

/// Every binding of `list` as WGSL, in order.
pub fn wgsl_declarations_of(list: &[Binding]) -> String {
    list.iter().enumerate().map(|(i, b)| b.wgsl(i)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_unique_and_found() {
        for (i, b) in BINDINGS.iter().enumerate() {
            assert_eq!(index_of(b.name), Some(i as u32), "{}", b.name);
        }
        for (i, b) in RIDE_BINDINGS.iter().enumerate() {
            assert_eq!(
                index_in(&RIDE_BINDINGS, b.name),
                Some(i as u32),
                "{}",
                b.name
            );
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
