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

/// Index of a state entry by its name, or the nearest valid name for the error.
pub fn state_index(name: &str) -> Result<usize, Option<&'static str>> {
    STATE_NAMES
        .iter()
        .position(|n| *n == name)
        .ok_or_else(|| super::params::nearest(name, STATE_NAMES))
}
