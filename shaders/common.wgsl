// What the ensemble and ride kernels share: RK4 on given roads (the twin
// of one step of src/integrate/rk4.rs, the road under each wheel at the
// step's start, middle and end given, the middle one serving k2 and k3),
// a state to and from its entries, and the lane-wise maximum.

// A state from its 14 entries in the order of src/model/state.rs, and back.
fn state_of(v: array<fp, 14>) -> State {
    return State(
        vec4<fp>(v[0], v[1], v[2], fp(0.0)),
        vec4<fp>(v[3], v[4], v[5], v[6]),
        vec4<fp>(v[7], v[8], v[9], fp(0.0)),
        vec4<fp>(v[10], v[11], v[12], v[13]),
    );
}

fn entries_of(y: State) -> array<fp, 14> {
    return array<fp, 14>(y.qb.x, y.qb.y, y.qb.z, y.qw.x, y.qw.y, y.qw.z, y.qw.w,
                         y.vb.x, y.vb.y, y.vb.z, y.vw.x, y.vw.y, y.vw.z, y.vw.w);
}

fn vmax4(a: vec4<fp>, b: vec4<fp>) -> vec4<fp> {
    return select(a, b, b > a);
}

fn axpy(y: State, h: fp, k: State) -> State {
    return State(y.qb + h * k.qb, y.qw + h * k.qw, y.vb + h * k.vb, y.vw + h * k.vw);
}

fn rk4_on(m: Member, r0: WheelRoad, r_half: WheelRoad, r1: WheelRoad, dt: fp, y: State) -> State {
    return rk4_from(m, derivative_on(m, r0, y), r_half, r1, dt, y);
}

// The same from k1, the derivative at the step's start (a ride has it from
// the last step's end).
fn rk4_from(m: Member, k1: State, r_half: WheelRoad, r1: WheelRoad, dt: fp, y: State) -> State {
    let h2 = fp(0.5) * dt;
    let k2 = derivative_on(m, r_half, axpy(y, h2, k1));
    let k3 = derivative_on(m, r_half, axpy(y, h2, k2));
    let k4 = derivative_on(m, r1, axpy(y, dt, k3));
    let h6 = dt / fp(6.0);
    return State(
        y.qb + h6 * (k1.qb + fp(2.0) * (k2.qb + k3.qb) + k4.qb),
        y.qw + h6 * (k1.qw + fp(2.0) * (k2.qw + k3.qw) + k4.qw),
        y.vb + h6 * (k1.vb + fp(2.0) * (k2.vb + k3.vb) + k4.vb),
        y.vw + h6 * (k1.vw + fp(2.0) * (k2.vw + k3.vw) + k4.vw),
    );
}
