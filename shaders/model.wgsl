// The vehicle model: twin of src/model/rhs.rs, same names, with the products
// and reciprocals of parameters that src/backend/lanes.rs hoists formed on the
// host (the `Member` record). The four corners (fl, fr, rl, rr) are the lanes
// of a vec4, where Rust loops `for c in 0..4`.
// The state is four vec4: body displacements (z_s, phi, theta, 0), wheel
// displacements, and their rates.

struct State {
    qb: vec4<fp>,
    qw: vec4<fp>,
    vb: vec4<fp>,
    vw: vec4<fp>,
}

// Set by the host for dispatches whose members all have the default
// exponents (1.5 suspension, 1.25 tire): the powers then take no branch on n.
// Both forms compute the same bits for those exponents.
override DEFAULT_EXPONENTS: bool = false;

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
    let x = d - m.delta_s;
    var spring: vec4<fp>;
    if DEFAULT_EXPONENTS {
        spring = x * sqrt(fabs4(x));
    } else {
        spring = signed_pow4(x, m.ns);
    }
    return m.ks * spring + damping * d_dot;
}

// Road displacement r and rate ṙ under each wheel.
struct WheelRoad {
    r: vec4<fp>,
    r_dot: vec4<fp>,
}

// The road at forcing phase phase = (sin ωt, cos ωt): r = A·sin(ωt + ψ)
// and its rate.
fn road(m: Member, phase: vec2<fp>) -> WheelRoad {
    return WheelRoad(
        phase.x * m.amp_cos + phase.y * m.amp_sin,
        phase.y * m.rate_cos - phase.x * m.rate_sin,
    );
}

// Tire forces T (positive pulls the wheel down) on the road `rd`.
fn tire_forces_on(m: Member, rd: WheelRoad, y: State) -> vec4<fp> {
    let w = y.qw - rd.r - m.delta_t;
    var spring: vec4<fp>;
    if DEFAULT_EXPONENTS {
        spring = w * sqrt(sqrt(fabs4(w)));
    } else {
        spring = signed_pow4(w, m.nt);
    }
    let force = m.kt * spring + m.ct * (y.vw - rd.r_dot);
    let pull = (force > vec4<fp>(0.0)) & vec4<bool>(m.geometry.w > fp(0.5));
    return select(force, vec4<fp>(0.0), pull);
}

// The state derivative at forcing phase `phase`.
fn derivative(m: Member, phase: vec2<fp>, y: State) -> State {
    return derivative_on(m, road(m, phase), y);
}

// The state derivative on the road `rd`.
fn derivative_on(m: Member, rd: WheelRoad, y: State) -> State {
    return derivative_parts(m, rd, y).dy;
}

// The derivative and what it was formed from that a ride's meter reads
// too: the body's sines and cosines and the tire forces.
struct Parts {
    dy: State,
    trig: vec4<fp>,
    tire: vec4<fp>,
}

// MODEL.md's equations of motion on the road `rd`, divisions by masses and
// inertias as products with the `gains` and `inv_mu` the host formed.
fn derivative_parts(m: Member, rd: WheelRoad, y: State) -> Parts {
    let g = m.drive.w;
    let trig = body_trig(y);
    let f = suspension_forces(m, trig, y);
    let tf = tire_forces_on(m, rd, y);
    var dy: State;
    dy.qb = y.vb;
    dy.qw = y.vw;
    dy.vb = vec4<fp>(
        -(f.x + f.y + f.z + f.w) * m.gains.x - g,
        trig.y * m.gains.y * ((-f.x + f.y) + (-f.z + f.w)),
        trig.w * (m.gains.z * (f.x + f.y) - m.gains.w * (f.z + f.w)),
        fp(0.0),
    );
    dy.vw = (f - tf) * m.inv_mu - g;
    return Parts(dy, trig, tf);
}
