//! Every kernel parses and validates with naga (no GPU needed), and the WGSL
//! struct layouts are exactly the Rust ones.

use fullcar::backend::gpu::layout::{float_bytes, kernel_source, Job, Member};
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
