//! Every kernel parses and validates with naga (no GPU needed), and the WGSL
//! struct layouts are exactly the Rust ones.

use fullcar::backend::gpu::bindings::{
    index_of, Binding, BindingKind, Element, BINDINGS, RIDE_BINDINGS,
};
use fullcar::backend::gpu::layout::{float_bytes, kernel_source, soa, Job, Member};
use fullcar::backend::gpu::ride_layout::{ride_kernel_source, Ride, RideJob};
use fullcar::ensemble::Precision;
use fullcar::model::{Params, Vehicle};
use naga::valid::{Capabilities, ValidationFlags, Validator};
use std::mem::offset_of;

fn module(p: Precision) -> naga::Module {
    naga::front::wgsl::parse_str(&kernel_source(p)).unwrap_or_else(|e| {
        panic!(
            "{} kernel does not parse: {}",
            p.name(),
            e.emit_to_string(&kernel_source(p))
        )
    })
}

fn struct_layout(m: &naga::Module, name: &str) -> (Vec<(String, u32)>, u32) {
    let ty = m
        .types
        .iter()
        .find(|(_, t)| t.name.as_deref() == Some(name))
        .unwrap_or_else(|| panic!("no struct {name}"))
        .1;
    match &ty.inner {
        naga::TypeInner::Struct { members, span } => (
            members
                .iter()
                .map(|mb| (mb.name.clone().unwrap(), mb.offset))
                .collect(),
            *span,
        ),
        other => panic!("{name} is not a struct: {other:?}"),
    }
}

#[test]
fn kernels_parse_and_validate() {
    for p in [Precision::F32, Precision::F64] {
        let m = module(p);
        Validator::new(ValidationFlags::all(), Capabilities::FLOAT64)
            .validate(&m)
            .unwrap_or_else(|e| panic!("{} kernel does not validate: {e:?}", p.name()));
        assert!(m.entry_points.iter().any(|e| e.name == "integrate"));
    }
}

#[test]
fn member_record_layout_matches_rust() {
    for p in [Precision::F32, Precision::F64] {
        let fb = float_bytes(p) as u32;
        let (fields, span) = struct_layout(&module(p), "Member");
        assert_eq!(span as usize, Member::LEN * fb as usize, "{}", p.name());
        let names: Vec<&str> = fields.iter().map(|f| f.0.as_str()).collect();
        assert_eq!(names, Member::FIELDS);
        for (i, (_, offset)) in fields.iter().enumerate() {
            assert_eq!(
                *offset,
                i as u32 * 4 * fb,
                "field {i} of Member in {}",
                p.name()
            );
        }
        let m = Member::pack(&Vehicle::new(&Params::default()), 1e-3, 300);
        let flat = m.values();
        assert_eq!(flat[..4], m.ks, "{}", p.name());
        assert_eq!(flat[4..8], m.ns, "{}", p.name());
        assert_eq!(flat[Member::LEN - 4..], m.drive, "{}", p.name());
    }
}

#[test]
fn job_uniform_layout_matches_rust() {
    let (fields, span) = struct_layout(&module(Precision::F32), "Job");
    assert_eq!(span as usize, std::mem::size_of::<Job>());
    let rust = [
        ("count", offset_of!(Job, count)),
        ("steps", offset_of!(Job, steps)),
        ("transient", offset_of!(Job, transient)),
        ("recorded", offset_of!(Job, recorded)),
        ("record_max", offset_of!(Job, record_max)),
        ("record_points", offset_of!(Job, record_points)),
        ("record_lyap", offset_of!(Job, record_lyap)),
        ("runaway", offset_of!(Job, runaway)),
        ("separation", offset_of!(Job, separation)),
        ("_pad0", offset_of!(Job, _pad0)),
        ("_pad1", offset_of!(Job, _pad1)),
        ("_pad2", offset_of!(Job, _pad2)),
    ];
    let wgsl: Vec<(&str, usize)> = fields
        .iter()
        .map(|(n, o)| (n.as_str(), *o as usize))
        .collect();
    assert_eq!(wgsl, rust);
}

/// What the composed kernel's bindings disagree with its declared list on,
/// read back with naga: each binding's number, name, address space and
/// element type, and any declared binding the kernel lacks.
fn binding_mismatches(source: &str, precision: Precision, list: &[Binding]) -> Vec<String> {
    let m = naga::front::wgsl::parse_str(source).expect("kernel parses");
    let mut found = vec![false; list.len()];
    let mut out = Vec::new();
    for (_, g) in m.global_variables.iter() {
        let Some(rb) = &g.binding else { continue };
        let name = g.name.clone().unwrap_or_default();
        let Some(want) = list.get(rb.binding as usize).filter(|_| rb.group == 0) else {
            out.push(format!(
                "`{name}` at @group({}) @binding({}) is not declared",
                rb.group, rb.binding
            ));
            continue;
        };
        found[rb.binding as usize] = true;
        if name != want.name {
            out.push(format!(
                "@binding({}) is `{name}`, declared `{}`",
                rb.binding, want.name
            ));
        }
        let kind = match g.space {
            naga::AddressSpace::Uniform => Some(BindingKind::Uniform),
            naga::AddressSpace::Storage { access } if access == naga::StorageAccess::LOAD => {
                Some(BindingKind::ReadOnly)
            }
            naga::AddressSpace::Storage { access }
                if access == naga::StorageAccess::LOAD | naga::StorageAccess::STORE =>
            {
                Some(BindingKind::ReadWrite)
            }
            _ => None,
        };
        if kind != Some(want.kind) {
            out.push(format!(
                "`{name}` is {:?}, declared {:?}",
                g.space, want.kind
            ));
        }
        let ty = &m.types[g.ty];
        let element = match (&ty.inner, ty.name.as_deref()) {
            (naga::TypeInner::Struct { .. }, Some("Job")) => Some(Element::Job),
            (naga::TypeInner::Struct { .. }, Some("RideJob")) => Some(Element::RideJob),
            (naga::TypeInner::Array { base, .. }, _) => {
                match (&m.types[*base].inner, m.types[*base].name.as_deref()) {
                    (naga::TypeInner::Struct { .. }, Some("Member")) => Some(Element::Member),
                    (naga::TypeInner::Struct { .. }, Some("Ride")) => Some(Element::Ride),
                    (naga::TypeInner::Scalar(s), _)
                        if s.kind == naga::ScalarKind::Float
                            && u64::from(s.width) == float_bytes(precision) =>
                    {
                        Some(Element::Float)
                    }
                    (naga::TypeInner::Scalar(s), _)
                        if s.kind == naga::ScalarKind::Uint && s.width == 4 =>
                    {
                        Some(Element::Word)
                    }
                    _ => None,
                }
            }
            _ => None,
        };
        if element != Some(want.element) {
            out.push(format!(
                "`{name}` holds {:?}, declared {:?}",
                ty.inner, want.element
            ));
        }
    }
    for (b, seen) in list.iter().zip(found) {
        if !seen {
            out.push(format!(
                "`{}` is declared but not bound in the kernel",
                b.name
            ));
        }
    }
    out
}

#[test]
fn kernel_bindings_are_the_declared_list() {
    for p in [Precision::F32, Precision::F64] {
        let bad = binding_mismatches(&kernel_source(p), p, &BINDINGS);
        assert!(bad.is_empty(), "{} kernel: {bad:#?}", p.name());
    }
}

/// The ride kernel (f64) parses, and its bindings are its declared list,
/// none written by hand.
#[test]
fn ride_kernel_bindings_are_the_declared_list() {
    let source = ride_kernel_source();
    let m = naga::front::wgsl::parse_str(&source).unwrap_or_else(|e| {
        panic!(
            "the ride kernel does not parse: {}",
            e.emit_to_string(&source)
        )
    });
    Validator::new(ValidationFlags::all(), Capabilities::FLOAT64)
        .validate(&m)
        .unwrap_or_else(|e| panic!("the ride kernel does not validate: {e:?}"));
    for entry in ["ride", "probe_road"] {
        assert!(m.entry_points.iter().any(|e| e.name == entry), "{entry}");
    }
    let (fields, span) = struct_layout(&m, "Ride");
    assert_eq!(span as usize, Ride::LEN * 8);
    let names: Vec<&str> = fields.iter().map(|f| f.0.as_str()).collect();
    assert_eq!(names, Ride::FIELDS);
    assert!(fields
        .iter()
        .enumerate()
        .all(|(i, f)| f.1 as usize == i * 32));
    let (fields, span) = struct_layout(&m, "RideJob");
    assert_eq!(span as usize, std::mem::size_of::<RideJob>());
    let offsets: Vec<usize> = fields.iter().map(|f| f.1 as usize).collect();
    assert_eq!(
        offsets,
        [
            offset_of!(RideJob, count),
            offset_of!(RideJob, steps),
            offset_of!(RideJob, _pad0),
            offset_of!(RideJob, _pad1)
        ]
    );
    let bad = binding_mismatches(&source, Precision::F64, &RIDE_BINDINGS);
    assert!(bad.is_empty(), "ride kernel: {bad:#?}");
    let hand_written = include_str!("../../shaders/ride.wgsl");
    assert!(
        !hand_written.contains("@binding("),
        "bindings are declared in Rust only"
    );
    assert!(
        !hand_written.contains("* job.count"),
        "index arithmetic is emitted from Rust only"
    );
}

/// The reflection check fails when two bindings are swapped: of different
/// kinds (states and status) and of the same kind and type (max_abs and
/// poincare, which only the names tell apart).
#[test]
fn swapped_bindings_fail_the_check() {
    let p = Precision::F32;
    let source = kernel_source(p);
    for (a, b) in [("states", "status"), ("max_abs", "poincare")] {
        let (ia, ib) = (index_of(a).unwrap(), index_of(b).unwrap());
        let swapped = source
            .replace(&format!("@binding({ia}) "), "@binding(SWAP) ")
            .replace(&format!("@binding({ib}) "), &format!("@binding({ia}) "))
            .replace("@binding(SWAP) ", &format!("@binding({ib}) "));
        assert_ne!(swapped, source);
        let bad = binding_mismatches(&swapped, p, &BINDINGS);
        assert!(
            bad.iter().any(|m| m.contains(a)) && bad.iter().any(|m| m.contains(b)),
            "{a} and {b}: {bad:#?}"
        );
    }
}

/// The structure-of-arrays index functions the kernel calls are the ones
/// emitted from Rust's layouts, each once.
#[test]
fn index_functions_come_from_the_rust_layouts() {
    let source = kernel_source(Precision::F32);
    for layout in soa::ALL {
        assert_eq!(source.matches(&layout.wgsl()).count(), 1, "{}", layout.name);
    }
    let hand_written = include_str!("../../shaders/ensemble.wgsl");
    assert!(
        !hand_written.contains("@binding("),
        "bindings are declared in Rust only"
    );
    assert!(
        !hand_written.contains("* job.count"),
        "index arithmetic is emitted from Rust only"
    );
}
