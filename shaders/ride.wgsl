// The ride kernel: one invocation drives one member over its road, the twin
// of src/backend/ride.rs (`drive` and `Meter`). Each dispatch advances every
// member still running by up to `job.steps` RK4 steps from its own step count;
// its state, filter states, sums and words stay in the device buffers between
// dispatches. The Ride record, the bindings, the index functions
// `state_at`, `meter_at` and `word_at`, the road kinds and the meter's
// layout are emitted into the prelude from Rust (src/backend/gpu/ride_layout.rs).

// ⌊x⌋ by integer conversion (no f64 floor on every driver).
fn floor_of(x: fp) -> fp {
    let k = fp(i32(x));
    return select(k, k - fp(1.0), k > x);
}

// x mod n in [0, n), exactly (Rust's rem_euclid): n·⌊x/n⌋ is exact and
// within a factor two of x, so the difference is too.
fn rem_euclid(x: fp, n: fp) -> fp {
    var r = x - n * floor_of(x / n);
    if r < fp(0.0) {
        r += n;
    }
    if r >= n {
        r -= n;
    }
    return r;
}

// Sample j of the track starting at `base`.
fn sample(base: u32, j: u32) -> fp {
    return profile[base + j];
}

// Height and slope of the sampled track at `base` at distance x: twin of
// `Profile::at` (cubic Hermite with central-difference slopes, periodic
// wrap, or held flat beyond the ends).
fn table_at(rd: Ride, base: u32, x: fp) -> vec2<fp> {
    let n = u32(rd.surface.z);
    let periodic = rd.surface.w > fp(0.5);
    var u = (x - rd.surface.x) / rd.surface.y;
    let inside = u >= fp(1.0) && u < fp(n - 2u);
    if periodic && !inside {
        u = rem_euclid(u, fp(n));
    } else if u <= fp(0.0) {
        return vec2<fp>(sample(base, 0u), fp(0.0));
    } else if u >= fp(n - 1u) {
        return vec2<fp>(sample(base, n - 1u), fp(0.0));
    }
    let i = min(u32(u), n - 1u);
    let s = u - fp(i);
    var y0: fp;
    var y1: fp;
    var m0: fp;
    var m1: fp;
    if inside {
        y0 = sample(base, i);
        y1 = sample(base, i + 1u);
        m0 = fp(0.5) * (y1 - sample(base, i - 1u));
        m1 = fp(0.5) * (sample(base, i + 2u) - y0);
    } else if periodic {
        y0 = sample(base, i);
        y1 = sample(base, (i + 1u) % n);
        m0 = fp(0.5) * (y1 - sample(base, (i + n - 1u) % n));
        m1 = fp(0.5) * (sample(base, (i + 2u) % n) - y0);
    } else {
        y0 = sample(base, i);
        y1 = sample(base, min(i + 1u, n - 1u));
        m0 = fp(0.5) * (y1 - sample(base, max(i, 1u) - 1u)) * select(fp(1.0), fp(2.0), i == 0u);
        m1 = fp(0.5) * (sample(base, min(i + 2u, n - 1u)) - y0) * select(fp(1.0), fp(2.0), i + 2u >= n);
    }
    let s2 = s * s;
    let s3 = s * s * s;
    let h = (fp(2.0) * s3 - fp(3.0) * s2 + fp(1.0)) * y0
        + (s3 - fp(2.0) * s2 + s) * m0
        + (fp(-2.0) * s3 + fp(3.0) * s2) * y1
        + (s3 - s2) * m1;
    let dh = (fp(6.0) * s2 - fp(6.0) * s) * y0
        + (fp(3.0) * s2 - fp(4.0) * s + fp(1.0)) * m0
        + (fp(-6.0) * s2 + fp(6.0) * s) * y1
        + (fp(3.0) * s2 - fp(2.0) * s) * m1;
    return vec2<fp>(h, dh / rd.surface.y);
}

// Height and slope of the left (xy) and right (zw) tracks at x: twin of
// `Profile::at_both` (one set of Hermite weights for both away from the ends).
fn table_both(rd: Ride, x: fp) -> vec4<fp> {
    let left = u32(rd.tracks.x);
    let right = u32(rd.tracks.y);
    let n = u32(rd.surface.z);
    let u = (x - rd.surface.x) / rd.surface.y;
    if !(u >= fp(1.0) && u < fp(n - 2u)) {
        return vec4<fp>(table_at(rd, left, x), table_at(rd, right, x));
    }
    let i = u32(u);
    let s = u - fp(i);
    let s2 = s * s;
    let s3 = s * s * s;
    let h00 = fp(2.0) * s3 - fp(3.0) * s2 + fp(1.0);
    let h10 = s3 - fp(2.0) * s2 + s;
    let h01 = fp(-2.0) * s3 + fp(3.0) * s2;
    let h11 = s3 - s2;
    let d00 = fp(6.0) * s2 - fp(6.0) * s;
    let d10 = fp(3.0) * s2 - fp(4.0) * s + fp(1.0);
    let d01 = fp(-6.0) * s2 + fp(6.0) * s;
    let d11 = fp(3.0) * s2 - fp(2.0) * s;
    let w = vec4<fp>(fp(-0.5) * h10, h00 - fp(0.5) * h11, h01 + fp(0.5) * h10, fp(0.5) * h11);
    let dw = vec4<fp>(fp(-0.5) * d10, d00 - fp(0.5) * d11, d01 + fp(0.5) * d10, fp(0.5) * d11);
    let inv_dx = rd.tracks.z;
    let yl = vec4<fp>(sample(left, i - 1u), sample(left, i), sample(left, i + 1u), sample(left, i + 2u));
    let yr = vec4<fp>(sample(right, i - 1u), sample(right, i), sample(right, i + 1u), sample(right, i + 2u));
    let hl = w.x * yl.x + w.y * yl.y + w.z * yl.z + w.w * yl.w;
    let dl = dw.x * yl.x + dw.y * yl.y + dw.z * yl.z + dw.w * yl.w;
    let hr = w.x * yr.x + w.y * yr.y + w.z * yr.z + w.w * yr.w;
    let dr = dw.x * yr.x + dw.y * yr.y + dw.z * yr.z + dw.w * yr.w;
    return vec4<fp>(hl, dl * inv_dx, hr, dr * inv_dx);
}

// Height and slope of the left (side 0) or right (1) track of an analytic
// surface at x: twin of `RoadInput::track`.
fn analytic_track(rd: Ride, side: u32, x: fp) -> vec2<fp> {
    let kind = u32(rd.road.x);
    if kind == ROAD_SINE_SPEED {
        let amp = rd.surface.x;
        let k = rd.surface.y;
        let phase = k * x + select(fp(0.0), rd.surface.z, side == 0u);
        let sc = sin_cos(phase);
        return vec2<fp>(amp * sc.x, amp * k * sc.y);
    }
    // A half-sine bump over [at, at + length] on the tracks of mask w.
    let length = rd.surface.y;
    let u = (x - rd.surface.z) / length;
    let on = (u32(rd.surface.w) & (1u << side)) != 0u;
    if !on || !(u >= fp(0.0) && u <= fp(1.0)) {
        return vec2<fp>(fp(0.0), fp(0.0));
    }
    let sc = sin_cos(PI * u);
    let height = rd.surface.x;
    return vec2<fp>(height * sc.x, height * PI / length * sc.y);
}

// Each wheel's road height and rate at time t: twin of `RoadInput::wheels`.
fn wheels(rd: Ride, t: fp) -> WheelRoad {
    let v = rd.road.y;
    let front = rd.road.z + v * t;
    let rear = front - rd.road.w;
    if u32(rd.road.x) == ROAD_TABLE {
        let f = table_both(rd, front);
        let r = table_both(rd, rear);
        return WheelRoad(vec4<fp>(f.x, f.z, r.x, r.z), vec4<fp>(v * f.y, v * f.w, v * r.y, v * r.w));
    }
    let fl = analytic_track(rd, 0u, front);
    let fr = analytic_track(rd, 1u, front);
    let rl = analytic_track(rd, 0u, rear);
    let rr = analytic_track(rd, 1u, rear);
    return WheelRoad(vec4<fp>(fl.x, fr.x, rl.x, rr.x), vec4<fp>(v * fl.y, v * fr.y, v * rl.y, v * rr.y));
}

// The ISO 2631-1 cascades' states: filter f's section k holds z[f*8 + k*2]
// and z[f*8 + k*2 + 1] (transposed direct form II, as signal::weighting).
struct Filters {
    z: array<fp, 32>,
}

// Filter f's weighted value of the next sample x.
fn filter_step(fs: ptr<function, Filters>, f: u32, x: fp) -> fp {
    var v = x;
    for (var k = 0u; k < SECTIONS; k++) {
        let c = (f * SECTIONS + k) * 5u;
        let j = f * 8u + k * 2u;
        let y = coeffs[c] * v + (*fs).z[j];
        (*fs).z[j] = coeffs[c + 1u] * v - coeffs[c + 3u] * y + (*fs).z[j + 1u];
        (*fs).z[j + 1u] = coeffs[c + 2u] * v - coeffs[c + 4u] * y;
        v = y;
    }
    return v;
}

fn finite_state(y: State) -> bool {
    let limit = vec4<fp>(FP_MAX);
    return all(fabs4(y.qb) <= limit) && all(fabs4(y.qw) <= limit)
        && all(fabs4(y.vb) <= limit) && all(fabs4(y.vw) <= limit);
}

fn load_ride_state(i: u32) -> State {
    var v: array<fp, 14>;
    for (var s = 0u; s < STATE_LEN; s++) {
        v[s] = states[state_at(0u, s, i)];
    }
    return state_of(v);
}

fn store_ride_state(i: u32, y: State) {
    let v = entries_of(y);
    for (var s = 0u; s < STATE_LEN; s++) {
        states[state_at(0u, s, i)] = v[s];
    }
}

fn vmax(a: fp, b: fp) -> fp {
    return select(a, b, b > a);
}

// One member's meter between dispatches (twin of `Meter`'s fields).
struct Sums {
    sq: array<fp, 7>,
    travel: vec4<fp>,
    travel_max: vec4<fp>,
    load: vec4<fp>,
    batch: vec3<fp>,
}

// Each dispatch drives every running member by up to `job.steps` steps.
@compute @workgroup_size(WORKGROUP_SIZE)
fn ride(@builtin(global_invocation_id) gid: vec3<u32>,
        @builtin(num_workgroups) groups: vec3<u32>) {
    let i = gid.x + gid.y * groups.x * WORKGROUP_SIZE;
    if i >= job.count || words[word_at(0u, WORD_DONE, i)] != 0u {
        return;
    }
    let m = members[i];
    let rd = rides[i];
    let dt = rd.test.y;
    let tolerance = rd.test.x;
    let settle = u32(rd.limits.x);
    let last = u32(rd.limits.y);
    let per_batch = u32(rd.limits.z);
    let min_batches = u32(rd.limits.w);
    var steps = words[word_at(0u, WORD_STEPS, i)];
    var recorded = words[word_at(0u, WORD_RECORDED, i)];
    var batch_n = words[word_at(0u, WORD_BATCH_N, i)];
    var batches = words[word_at(0u, WORD_BATCHES, i)];
    var off = vec4<u32>(words[word_at(0u, WORD_OFF, i)], words[word_at(0u, WORD_OFF + 1u, i)],
                        words[word_at(0u, WORD_OFF + 2u, i)], words[word_at(0u, WORD_OFF + 3u, i)]);
    var fs: Filters;
    for (var j = 0u; j < 32u; j++) {
        fs.z[j] = meter[meter_at(0u, METER_FILTERS + j, i)];
    }
    var sums: Sums;
    for (var j = 0u; j < 7u; j++) {
        sums.sq[j] = meter[meter_at(0u, METER_SQUARES + j, i)];
    }
    for (var c = 0u; c < 4u; c++) {
        sums.travel[c] = meter[meter_at(0u, METER_TRAVEL + c, i)];
        sums.travel_max[c] = meter[meter_at(0u, METER_TRAVEL_MAX + c, i)];
        sums.load[c] = meter[meter_at(0u, METER_LOAD + c, i)];
    }
    for (var j = 0u; j < 3u; j++) {
        sums.batch[j] = meter[meter_at(0u, METER_BATCH + j, i)];
    }
    var y = load_ride_state(i);
    // The road at the step's start is the last step's end (its time t + dt).
    let start = wheels(rd, select(fp(0.0), fp(steps - 1u) * dt + dt, steps > 0u));
    // The derivative at each step's start is the last one's at its end.
    var k = derivative_on(m, start, y);
    var status = STATUS_OK;
    var done = false;
    var converged = 0u;
    for (var g = 0u; g < job.steps; g++) {
        let t = fp(steps) * dt;
        let middle = wheels(rd, t + fp(0.5) * dt);
        let end = wheels(rd, t + dt);
        y = rk4_from(m, k, middle, end, dt, y);
        let parts = derivative_parts(m, end, y);
        k = parts.dy;
        steps += 1u;
        if !finite_state(y) {
            status = STATUS_NON_FINITE;
            done = true;
            break;
        }
        let qb = fabs4(y.qb);
        let qw = fabs4(y.qw);
        if any(qb > vec4<fp>(RUNAWAY)) || any(qw > vec4<fp>(RUNAWAY)) {
            status = STATUS_RUNAWAY;
            done = true;
            break;
        }
        if steps >= last {
            done = true;
        }
        // The filters run from the start; the sums once the settling is past.
        let trig = parts.trig;
        let a = k.vb;
        let seat = a.x + rd.seat.x * (trig.y * a.y - trig.x * y.vb.y * y.vb.y)
            + rd.seat.y * (trig.w * a.z - trig.z * y.vb.z * y.vb.z);
        let w_cg = filter_step(&fs, 0u, a.x);
        let w_seat = filter_step(&fs, 1u, seat);
        let w_roll = filter_step(&fs, 2u, a.y);
        let w_pitch = filter_step(&fs, 3u, a.z);
        if steps > settle {
            recorded += 1u;
            sums.sq[0] += a.x * a.x;
            sums.sq[1] += w_cg * w_cg;
            sums.sq[2] += w_seat * w_seat;
            sums.sq[3] += w_roll * w_roll;
            sums.sq[4] += w_pitch * w_pitch;
            let w2 = w_seat * w_seat;
            sums.sq[5] += w2 * w2;
            sums.sq[6] = vmax(sums.sq[6], fabs(w_seat));
            let la = lat(m);
            let lo = lon(m);
            let travel = la * trig.x + lo * trig.z + y.qb.x - y.qw;
            let load = -parts.tire;
            let ratio = (load - rd.static_load) / rd.static_load;
            sums.travel += travel * travel;
            sums.travel_max = vmax4(sums.travel_max, fabs4(travel));
            sums.load += ratio * ratio;
            off += select(vec4<u32>(0u), vec4<u32>(1u), load <= vec4<fp>(0.0));
            // The batch-means test on the seat's mean square (Welford's
            // running mean and sum of squares of the batch means).
            sums.batch.x += w2;
            batch_n += 1u;
            if batch_n == per_batch {
                let mean = sums.batch.x / fp(batch_n);
                batches += 1u;
                let delta = mean - sums.batch.y;
                sums.batch.y += delta / fp(batches);
                sums.batch.z += delta * (mean - sums.batch.y);
                sums.batch.x = fp(0.0);
                batch_n = 0u;
            }
            if tolerance > fp(0.0) && recorded % per_batch == 0u
                && batches >= min_batches && batches >= 2u {
                let b = fp(batches);
                let var_b = sums.batch.z / (b - fp(1.0));
                let se = select(fp(0.0), sqrt(var_b / b) / sums.batch.y, sums.batch.y > fp(0.0));
                if se < tolerance {
                    converged = 1u;
                    done = true;
                }
            }
        }
        if done {
            break;
        }
    }
    store_ride_state(i, y);
    words[word_at(0u, WORD_STATUS, i)] = status;
    words[word_at(0u, WORD_STEPS, i)] = steps;
    words[word_at(0u, WORD_RECORDED, i)] = recorded;
    words[word_at(0u, WORD_BATCH_N, i)] = batch_n;
    words[word_at(0u, WORD_BATCHES, i)] = batches;
    words[word_at(0u, WORD_CONVERGED, i)] = converged;
    words[word_at(0u, WORD_DONE, i)] = select(0u, 1u, done);
    for (var c = 0u; c < 4u; c++) {
        words[word_at(0u, WORD_OFF + c, i)] = off[c];
    }
    for (var j = 0u; j < 32u; j++) {
        meter[meter_at(0u, METER_FILTERS + j, i)] = fs.z[j];
    }
    for (var j = 0u; j < 7u; j++) {
        meter[meter_at(0u, METER_SQUARES + j, i)] = sums.sq[j];
    }
    for (var c = 0u; c < 4u; c++) {
        meter[meter_at(0u, METER_TRAVEL + c, i)] = sums.travel[c];
        meter[meter_at(0u, METER_TRAVEL_MAX + c, i)] = sums.travel_max[c];
        meter[meter_at(0u, METER_LOAD + c, i)] = sums.load[c];
    }
    for (var j = 0u; j < 3u; j++) {
        meter[meter_at(0u, METER_BATCH + j, i)] = sums.batch[j];
    }
}

// Test entry point (`GpuBackend::probe_road`): member i's road under each
// wheel at the time held in its state entry 0, heights to meter entries 0–3
// and rates to 4–7; checked against `RoadInput::wheels`.
@compute @workgroup_size(WORKGROUP_SIZE)
fn probe_road(@builtin(global_invocation_id) gid: vec3<u32>,
              @builtin(num_workgroups) groups: vec3<u32>) {
    let i = gid.x + gid.y * groups.x * WORKGROUP_SIZE;
    if i >= job.count {
        return;
    }
    let r = wheels(rides[i], states[state_at(0u, 0u, i)]);
    for (var c = 0u; c < 4u; c++) {
        meter[meter_at(0u, c, i)] = r.r[c];
        meter[meter_at(0u, 4u + c, i)] = r.r_dot[c];
    }
}
