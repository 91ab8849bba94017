// The vehicle model: line-by-line twin of src/model/rhs.rs, same names. The four
// corners (fl, fr, rl, rr) are the lanes of a vec4, where Rust loops `for c in 0..4`.
// The state is four vec4: body displacements (z_s, phi, theta, 0), wheel
// displacements, and their rates.

struct State {
    qb: vec4<fp>,
    qw: vec4<fp>,
    vb: vec4<fp>,
    vw: vec4<fp>,
}

fn signed_pow4(d: vec4<fp>, n: vec4<fp>) -> vec4<fp> {
    return vec4<fp>(signed_pow(d.x, n.x), signed_pow(d.y, n.y), signed_pow(d.z, n.z), signed_pow(d.w, n.w));
}

// Lateral lever: +s/2 on the left, −s/2 on the right.
fn lat(m: Member) -> vec4<fp> {
    let h = m.geometry.x;
    return vec4<fp>(h, -h, h, -h);
}

// Longitudinal lever: −a at the front, +b at the rear.
fn lon(m: Member) -> vec4<fp> {
    return vec4<fp>(-m.geometry.y, -m.geometry.y, m.geometry.z, m.geometry.z);
}

// Sine and cosine of roll and pitch: (sin_phi, cos_phi, sin_theta, cos_theta).
fn body_trig(y: State) -> vec4<fp> {
    return vec4<fp>(sin_cos(y.qb.y), sin_cos(y.qb.z));
}

// Suspension forces F (positive pulls body down, wheel up).
fn suspension_forces(m: Member, trig: vec4<fp>, y: State) -> vec4<fp> {
    let la = lat(m);
    let lo = lon(m);
    let d = la * trig.x + lo * trig.z + y.qb.x - y.qw;
    let d_dot = la * trig.y * y.vb.y + lo * trig.w * y.vb.z + y.vb.x - y.vw;
    let damping = select(m.c_comp, m.c_ext, d_dot >= vec4<fp>(0.0));
    return m.ks * signed_pow4(d - m.delta_s, m.ns) + damping * d_dot;
}

// Tire forces T (positive pulls the wheel down) at forcing phase
// phase = (sin ωt, cos ωt).
fn tire_forces(m: Member, phase: vec2<fp>, y: State) -> vec4<fp> {
    let amp = m.drive.x;
    let omega = m.drive.y;
    let r = amp * (phase.x * m.road_cos + phase.y * m.road_sin);
    let r_dot = amp * omega * (phase.y * m.road_cos - phase.x * m.road_sin);
    let spring = m.kt * signed_pow4(y.qw - r - m.delta_t, m.nt);
    let force = spring + m.ct * (y.vw - r_dot);
    let pull = (force > vec4<fp>(0.0)) & vec4<bool>(m.geometry.w > fp(0.5));
    return select(force, vec4<fp>(0.0), pull);
}

// The state derivative: MODEL.md's equations of motion.
fn derivative(m: Member, phase: vec2<fp>, y: State) -> State {
    let m_s = m.body.x;
    let i_phi = m.body.y;
    let i_theta = m.body.z;
    let g = m.body.w;
    let half_s = m.geometry.x;
    let a = m.geometry.y;
    let b = m.geometry.z;
    let trig = body_trig(y);
    let f = suspension_forces(m, trig, y);
    let tf = tire_forces(m, phase, y);
    var dy: State;
    dy.qb = y.vb;
    dy.qw = y.vw;
    dy.vb = vec4<fp>(
        -(f.x + f.y + f.z + f.w) / m_s - g,
        half_s * trig.y * ((-f.x + f.y) + (-f.z + f.w)) / i_phi,
        trig.w * (a * (f.x + f.y) - b * (f.z + f.w)) / i_theta,
        fp(0.0),
    );
    dy.vw = (f - tf) / m.mu - g;
    return dy;
}
