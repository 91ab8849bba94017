//! The state vector's layout and names (MODEL.md, "Degrees of freedom and state").

/// Number of degrees of freedom (displacements).
pub const DOF: usize = 7;
/// Length of the state: seven displacements then their seven rates.
pub const STATE_LEN: usize = 2 * DOF;

/// One state: `[z_s, phi, theta, z_ufl, z_ufr, z_url, z_urr, rates...]`.
pub type State = [f64; STATE_LEN];

/// Column and CLI names of the state entries, in index order.
pub const STATE_NAMES: [&str; STATE_LEN] = [
    "z_s",
    "phi",
    "theta",
    "z_ufl",
    "z_ufr",
    "z_url",
    "z_urr",
    "z_s_dot",
    "phi_dot",
    "theta_dot",
    "z_ufl_dot",
    "z_ufr_dot",
    "z_url_dot",
    "z_urr_dot",
];

/// Unit of each displacement, for axis labels.
pub const DOF_UNITS: [&str; DOF] = ["m", "rad", "rad", "m", "m", "m", "m"];

/// The symbol of each displacement in figures (φ roll, θ pitch).
pub const DOF_SYMBOLS: [&str; DOF] = ["z_s", "φ", "θ", "z_ufl", "z_ufr", "z_url", "z_urr"];

/// The symbol of state entry `i` in figures: a displacement's, or d…/dt of one.
pub fn symbol(i: usize) -> String {
    if i < DOF {
        DOF_SYMBOLS[i].to_string()
    } else {
        format!("d{}/dt", DOF_SYMBOLS[i - DOF])
    }
}

/// The unit of state entry `i`: a displacement's, or it per second.
pub fn unit(i: usize) -> String {
    if i < DOF {
        DOF_UNITS[i].to_string()
    } else {
        format!("{}/s", DOF_UNITS[i - DOF])
    }
}

/// Index of a state entry by its name (in any case, as keys are), or the
/// nearest valid name for the error.
pub fn state_index(name: &str) -> Result<usize, Option<&'static str>> {
    STATE_NAMES
        .iter()
        .position(|n| n.eq_ignore_ascii_case(name))
        .ok_or_else(|| super::params::nearest(name, STATE_NAMES))
}

/// Why a state assignment (`NAME=VALUE`) was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StateError {
    /// No state entry has this name.
    #[error("unknown state name `{name}`{}; names are those of the CSV columns, e.g. z_s, phi_dot",
        .nearest.map(|n| format!(" (did you mean `{n}`?)")).unwrap_or_default())]
    Name {
        /// The name given.
        name: String,
        /// The nearest valid name, if one is near.
        nearest: Option<&'static str>,
    },
}

/// The index of the state entry `name`.
pub fn state_entry(name: &str) -> Result<usize, StateError> {
    state_index(name).map_err(|nearest| StateError::Name {
        name: name.to_string(),
        nearest,
    })
}
