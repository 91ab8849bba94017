//! Everything the Rust host and the WGSL kernels must agree on, defined once
//! here and emitted into the shader prelude: the per-member record, the job
//! uniform, state and record layouts, status codes and the workgroup size.
//!
//! **Invariant.** Whatever Rust and WGSL share is defined once, here (and in
//! `bindings`), and emitted into the shader source; `tests/it/shaders.rs`
//! checks every layout and binding with naga.

use crate::backend::vector::{COS_MINIMAX, PIO2_HI, PIO2_LO, SIN_MINIMAX};
use crate::ensemble::{Precision, Status};
use crate::model::{Vehicle, DOF, STATE_LEN};

/// Invocations per workgroup; one invocation integrates one member.
pub const WORKGROUP_SIZE: u32 = 64;

macro_rules! vec4_record {
    ($(#[$meta:meta])* $name:ident { $($(#[$fmeta:meta])* $field:ident),* $(,)? }) => {
        $(#[$meta])*
        #[derive(Debug, Clone, Copy, Default, PartialEq)]
        pub struct $name { $($(#[$fmeta])* pub $field: [f64; 4],)* }

        impl $name {
            /// Field names in memory order (each a vec4 of the shader's float type).
            pub const FIELDS: &'static [&'static str] = &[$(stringify!($field)),*];

            /// Floats per record.
            pub const LEN: usize = 4 * Self::FIELDS.len();

            /// The fields in memory order.
            pub fn values(&self) -> [f64; Self::LEN] {
                let mut out = [0.0; Self::LEN];
                let mut k = 0;
                $(
                    out[k..k + 4].copy_from_slice(&self.$field);
                    k += 4;
                )*
                debug_assert_eq!(k, Self::LEN);
                out
            }
        }
    };
}
pub(super) use vec4_record;

vec4_record! {
    /// One member's parameter-only quantities, as the kernels read them. Corner
    /// vectors are (fl, fr, rl, rr), as the `[f64; 4]` arrays of [`Vehicle`].
    /// Products and reciprocals of parameters are formed here, in f64, once
    /// per member (as `backend::lanes` does for the CPU), so the kernel
    /// divides by no parameter and rounds each of them once.
    Member {
        /// Suspension spring coefficient 100^(n−1)·k of each corner
        ks,
        /// Suspension spring exponent
        ns,
        /// Static suspension deflection (m)
        delta_s,
        /// Suspension damping in extension, D_N·c
        c_ext,
        /// Suspension damping in compression
        c_comp,
        /// Tire spring coefficient
        kt,
        /// Tire spring exponent
        nt,
        /// Static tire deflection (m)
        delta_t,
        /// Tire damping
        ct,
        /// 1/μ of each wheel
        inv_mu,
        /// A·cos of each corner's road phase offset
        amp_cos,
        /// A·sin of each corner's road phase offset
        amp_sin,
        /// A·ω·cos of the offset (the road rate's terms)
        rate_cos,
        /// A·ω·sin of the offset
        rate_sin,
        /// (1/m_s, (s/2)/I_φ, a/I_θ, b/I_θ)
        gains,
        /// (s/2, a, b, 1 if unilateral tire contact else 0)
        geometry,
        /// (π / steps per period (one half-step of phase), dt, steps per period, g)
        drive,
    }
}

impl Member {
    /// Packs a precomputed vehicle and its step grid.
    pub fn pack(v: &Vehicle, dt: f64, steps_per_period: u32) -> Member {
        let p = &v.params;
        Member {
            ks: v.ks,
            ns: v.ns,
            delta_s: v.delta_s,
            c_ext: v.c_ext,
            c_comp: v.c_comp,
            kt: v.kt,
            nt: v.nt,
            delta_t: v.delta_t,
            ct: v.ct,
            inv_mu: v.inv_mu,
            amp_cos: v.amp_cos,
            amp_sin: v.amp_sin,
            rate_cos: v.rate_cos,
            rate_sin: v.rate_sin,
            gains: v.gains,
            geometry: [v.half_s, p.a, p.b, if v.unilateral { 1.0 } else { 0.0 }],
            drive: [
                std::f64::consts::PI / steps_per_period as f64,
                dt,
                steps_per_period as f64,
                p.g,
            ],
        }
    }
}

/// The uniform each dispatch reads: which members and periods to integrate.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct Job {
    /// Members in this chunk.
    pub count: u32,
    /// Steps each member advances from its cursor in this dispatch.
    pub steps: u32,
    /// Transient periods of the schedule.
    pub transient: u32,
    /// Recorded periods of the schedule.
    pub recorded: u32,
    /// 1 to record max |q|, Poincaré points, Lyapunov growth factors.
    pub record_max: u32,
    /// 1 to record Poincaré points.
    pub record_points: u32,
    /// 1 to record Lyapunov growth factors.
    pub record_lyap: u32,
    /// The schedule's runaway bound (m or rad).
    pub runaway: f32,
    /// Separation of the Lyapunov shadow trajectory.
    pub separation: f32,
    /// Padding to 16 bytes (uniform layout).
    pub _pad0: u32,
    /// Padding.
    pub _pad1: u32,
    /// Padding.
    pub _pad2: u32,
}

/// The job struct as WGSL (field order and types of [`Job`]).
pub const JOB_WGSL: &str = "struct Job {
    count: u32,
    steps: u32,
    transient: u32,
    recorded: u32,
    record_max: u32,
    record_points: u32,
    record_lyap: u32,
    runaway: f32,
    separation: f32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}
";

/// Bytes of one float of `precision`.
pub fn float_bytes(precision: Precision) -> u64 {
    match precision {
        Precision::F32 => 4,
        Precision::F64 => 8,
    }
}

/// Structure-of-arrays layouts in global memory, for `count` members: entry
/// `s` of slot `j` of member `i` at `(j * entries + s) * count + i`. The
/// kernel's index functions are emitted from these same descriptions
/// ([`soa::Soa::wgsl`]), so host and shader cannot disagree on an index.
pub mod soa {
    use super::{DOF, STATE_LEN};

    /// One structure-of-arrays layout.
    #[derive(Debug, Clone, Copy, PartialEq, Eq)]
    pub struct Soa {
        /// The WGSL index function is `{name}_at(j, s, i)`.
        pub name: &'static str,
        /// Entries per slot.
        pub entries: usize,
    }

    impl Soa {
        /// Index of entry `s` of slot `j` of member `i` of `count`.
        pub const fn index(&self, j: usize, s: usize, i: usize, count: usize) -> usize {
            (j * self.entries + s) * count + i
        }

        /// The same index as a WGSL function of the job's member count.
        pub fn wgsl(&self) -> String {
            format!(
                "fn {}_at(j: u32, s: u32, i: u32) -> u32 {{\n    return (j * {}u + s) * job.count + i;\n}}\n",
                self.name, self.entries
            )
        }
    }

    /// States, and the Lyapunov shadow states (one slot).
    pub const STATES: Soa = Soa {
        name: "state",
        entries: STATE_LEN,
    };
    /// max |q| of each displacement, one slot per recorded period.
    pub const MAX_ABS: Soa = Soa {
        name: "max",
        entries: DOF,
    };
    /// Poincaré points, one slot per recorded period.
    pub const POINTS: Soa = Soa {
        name: "point",
        entries: STATE_LEN,
    };
    /// Lyapunov growth factors, one slot per recorded period.
    pub const GROWTH: Soa = Soa {
        name: "growth",
        entries: 1,
    };
    /// Status words (one slot): status code, failed period, steps done, total steps.
    pub const STATUS: Soa = Soa {
        name: "status",
        entries: STATUS_WORDS,
    };
    /// Every layout, in the order their functions are emitted.
    pub const ALL: [Soa; 5] = [STATES, MAX_ABS, POINTS, GROWTH, STATUS];

    /// Status words per member: status code, failed period, steps done, total steps.
    pub const STATUS_WORDS: usize = 4;
    /// Word `w` of [`STATUS`] is the status code.
    pub const WORD_STATUS: usize = 0;
    /// Word 1: the period at whose end the member failed.
    pub const WORD_FAILED_AT: usize = 1;
    /// Word 2: steps done.
    pub const WORD_DONE: usize = 2;
    /// Word 3: total steps.
    pub const WORD_TOTAL: usize = 3;

    /// Entry `s` of member `i`'s state.
    pub fn state(s: usize, i: usize, count: usize) -> usize {
        STATES.index(0, s, i, count)
    }
    /// max |q| entry `s` of member `i` in recorded period `j`.
    pub fn period_max(j: usize, s: usize, i: usize, count: usize) -> usize {
        MAX_ABS.index(j, s, i, count)
    }
    /// Poincaré point entry `s` of member `i` at recorded period `j`.
    pub fn point(j: usize, s: usize, i: usize, count: usize) -> usize {
        POINTS.index(j, s, i, count)
    }
    /// Growth factor of member `i` in recorded period `j`.
    pub fn growth(j: usize, i: usize, count: usize) -> usize {
        GROWTH.index(j, 0, i, count)
    }
}

/// What every kernel's prelude starts with: the float type, the constants
/// shared with Rust, the `Member` record and the precision-specific
/// elementary functions.
pub fn common_prelude(precision: Precision) -> String {
    let mut s = String::from("// Generated by src/backend/gpu/layout.rs; do not edit.\n");
    let (fp, fp_max, math) = match precision {
        Precision::F32 => (
            "f32",
            "3.4028234e38",
            include_str!("../../../shaders/math_f32.wgsl"),
        ),
        Precision::F64 => (
            "f64",
            "1.7976931348623157e308",
            include_str!("../../../shaders/math_f64.wgsl"),
        ),
    };
    s += &format!("alias fp = {fp};\n");
    s += &format!("const FP_MAX: fp = {fp_max};\n");
    s += &format!("const STATE_LEN: u32 = {STATE_LEN}u;\nconst DOF: u32 = {DOF}u;\n");
    s += &format!("const WORKGROUP_SIZE: u32 = {WORKGROUP_SIZE}u;\n");
    s += &format!(
        "const STATUS_OK: u32 = {}u;\nconst STATUS_NON_FINITE: u32 = {}u;\nconst STATUS_RUNAWAY: u32 = {}u;\n",
        Status::OK,
        Status::NON_FINITE,
        Status::RUNAWAY
    );
    s += "struct Member {\n";
    for f in Member::FIELDS {
        s += &format!("    {f}: vec4<fp>,\n");
    }
    s += "}\n";
    if precision == Precision::F64 {
        s += &f64_constants();
    }
    s += math;
    s
}

/// The ensemble kernel's prelude: the common one, then its status words,
/// job uniform, bindings and structure-of-arrays index functions.
pub fn prelude(precision: Precision) -> String {
    let mut s = common_prelude(precision);
    s += &format!(
        "const WORD_STATUS: u32 = {}u;\nconst WORD_FAILED_AT: u32 = {}u;\nconst WORD_DONE: u32 = {}u;\nconst WORD_TOTAL: u32 = {}u;\n",
        soa::WORD_STATUS,
        soa::WORD_FAILED_AT,
        soa::WORD_DONE,
        soa::WORD_TOTAL
    );
    s += JOB_WGSL;
    s += &super::bindings::wgsl_declarations();
    for layout in soa::ALL {
        s += &layout.wgsl();
    }
    s
}

/// The f64 shader's range-reduction constants and sine and cosine
/// polynomials: those of the CPU engine (`backend::vector`), as WGSL, so both
/// engines evaluate the same minimax polynomials by Horner's rule with FMAs.
fn f64_constants() -> String {
    let mut s = format!("const PIO2_HI: fp = {PIO2_HI:e};\nconst PIO2_LO: fp = {PIO2_LO:e};\n");
    for (name, coefficients) in [("sin_minimax", SIN_MINIMAX), ("cos_minimax", COS_MINIMAX)] {
        let (last, rest) = coefficients.split_last().expect("coefficients");
        let mut p = format!("fp({last:e})");
        for c in rest.iter().rev() {
            p = format!("fma(z, {p}, fp({c:e}))");
        }
        s += &format!("fn {name}(z: fp) -> fp {{\n    return {p};\n}}\n");
    }
    s
}

/// The complete kernel source for `precision`.
pub fn kernel_source(precision: Precision) -> String {
    prelude(precision)
        + include_str!("../../../shaders/model.wgsl")
        + include_str!("../../../shaders/common.wgsl")
        + include_str!("../../../shaders/ensemble.wgsl")
}
