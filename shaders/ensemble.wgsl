// The ensemble kernel: one invocation integrates one member with RK4 on its
// period grid, state in
// registers; only the records (max |q|, Poincaré points, status) and the state
// at the end of the dispatch are written to memory. The bindings, and the
// structure-of-arrays index functions `state_at`, `max_at`, `point_at`,
// `growth_at` and `status_at`, are emitted into the prelude from Rust
// (src/backend/gpu/bindings.rs and layout.rs).

// One RK4 step; phases at the step's start, middle and end.
fn rk4_step(m: Member, p0: vec2<fp>, p_half: vec2<fp>, p1: vec2<fp>, dt: fp, y: State) -> State {
    return rk4_on(m, road(m, p0), road(m, p_half), road(m, p1), dt, y);
}

// Forcing phase (sin, cos) at half-step j of the period: the angle j·(π/n)
// comes from the integer step index, never from an accumulated time.
fn phase_at(j: u32, half_step: fp) -> vec2<fp> {
    return sin_cos(fp(j) * half_step);
}

// Where a state is loaded from or stored to.
const TO_STATES: u32 = 0u;
const TO_POINTS: u32 = 1u;
const TO_SHADOW: u32 = 2u;

fn load_entry(dest: u32, k: u32) -> fp {
    if dest == TO_SHADOW {
        return shadow[k];
    }
    return states[k];
}

fn load_state(dest: u32, i: u32) -> State {
    var v: array<fp, 14>;
    for (var s = 0u; s < STATE_LEN; s++) {
        v[s] = load_entry(dest, state_at(0u, s, i));
    }
    return state_of(v);
}

// Writes the 14 state entries of member i: its state or shadow, or its
// Poincaré point of recorded period j.
fn store_state(dest: u32, j: u32, i: u32, y: State) {
    let v = entries_of(y);
    for (var s = 0u; s < STATE_LEN; s++) {
        if dest == TO_POINTS {
            poincare[point_at(j, s, i)] = v[s];
        } else if dest == TO_SHADOW {
            shadow[state_at(0u, s, i)] = v[s];
        } else {
            states[state_at(0u, s, i)] = v[s];
        }
    }
}

fn distance(a: State, b: State) -> fp {
    let d0 = a.qb - b.qb;
    let d1 = a.qw - b.qw;
    let d2 = a.vb - b.vb;
    let d3 = a.vw - b.vw;
    return sqrt(dot(d0, d0) + dot(d1, d1) + dot(d2, d2) + dot(d3, d3));
}

// Pulls the shadow back to the separation d0 along the current direction
// (twin of `renormalize` in src/integrate/lyapunov.rs); returns d / d0.
fn renormalize(y: State, ys: ptr<function, State>, d0: fp) -> fp {
    let d = distance(y, *ys);
    if d > fp(0.0) && d <= FP_MAX {
        let s = d0 / d;
        *ys = State(y.qb + ((*ys).qb - y.qb) * s, y.qw + ((*ys).qw - y.qw) * s,
                    y.vb + ((*ys).vb - y.vb) * s, y.vw + ((*ys).vw - y.vw) * s);
    }
    return d / d0;
}

// Status of a state at a period end (twin of `Status::of_state`).
fn status_of(y: State) -> u32 {
    let limit = vec4<fp>(FP_MAX);
    let qb = fabs4(y.qb);
    let qw = fabs4(y.qw);
    let finite = all(qb <= limit) && all(qw <= limit)
        && all(fabs4(y.vb) <= limit) && all(fabs4(y.vw) <= limit);
    if !finite {
        return STATUS_NON_FINITE;
    }
    let bound = vec4<fp>(fp(job.runaway));
    if any(qb > bound) || any(qw > bound) {
        return STATUS_RUNAWAY;
    }
    return STATUS_OK;
}

fn load_max(j: u32, i: u32, mb: ptr<function, vec4<fp>>, mw: ptr<function, vec4<fp>>) {
    *mb = vec4<fp>(max_abs[max_at(j, 0u, i)], max_abs[max_at(j, 1u, i)],
                   max_abs[max_at(j, 2u, i)], fp(0.0));
    *mw = vec4<fp>(max_abs[max_at(j, 3u, i)], max_abs[max_at(j, 4u, i)],
                   max_abs[max_at(j, 5u, i)], max_abs[max_at(j, 6u, i)]);
}

fn store_max(j: u32, i: u32, mb: vec4<fp>, mw: vec4<fp>) {
    let mv = array<fp, 7>(mb.x, mb.y, mb.z, mw.x, mw.y, mw.z, mw.w);
    for (var s = 0u; s < DOF; s++) {
        max_abs[max_at(j, s, i)] = mv[s];
    }
}

// Each dispatch advances every member by up to `job.steps` RK4 steps from its
// own cursor (status word 2) towards its own total (status word 3): members
// with different steps per period or periods finish at different dispatches,
// and no invocation loops more than `job.steps` times (Mesa's llvmpipe
// silently stops a loop after 65535 iterations). max |q| is kept per recorded
// period; a period cut by a dispatch boundary keeps its running value in its
// own slot.
@compute @workgroup_size(WORKGROUP_SIZE)
fn integrate(@builtin(global_invocation_id) gid: vec3<u32>,
             @builtin(num_workgroups) groups: vec3<u32>) {
    let i = gid.x + gid.y * groups.x * WORKGROUP_SIZE;
    if i >= job.count || status[status_at(0u, WORD_STATUS, i)] != STATUS_OK {
        return;
    }
    let m = members[i];
    let half_step = m.drive.x;
    let dt = m.drive.y;
    let n = u32(m.drive.z);
    let total = status[status_at(0u, WORD_TOTAL, i)];
    var g = status[status_at(0u, WORD_DONE, i)];
    let g_end = min(g + job.steps, total);
    var y = load_state(TO_STATES, i);
    let lyap = job.record_lyap != 0u;
    let record_max = job.record_max != 0u;
    let d0 = fp(job.separation);
    var ys = y;
    if lyap {
        ys = load_state(TO_SHADOW, i);
    }
    var p = g / n;
    var k = g % n;
    var mb = vec4<fp>(0.0);
    var mw = vec4<fp>(0.0);
    if record_max && k > 0u && p >= job.transient {
        load_max(p - job.transient, i, &mb, &mw);
    }
    var p0 = phase_at(2u * k, half_step);
    for (; g < g_end; g++) {
        let recording = p >= job.transient;
        if k == 0u && recording {
            mb = fabs4(y.qb);
            mw = fabs4(y.qw);
        }
        let p_half = phase_at(2u * k + 1u, half_step);
        let p1 = phase_at(2u * k + 2u, half_step);
        y = rk4_step(m, p0, p_half, p1, dt, y);
        if lyap {
            ys = rk4_step(m, p0, p_half, p1, dt, ys);
        }
        p0 = p1;
        if recording && record_max {
            mb = vmax4(mb, fabs4(y.qb));
            mw = vmax4(mw, fabs4(y.qw));
        }
        k += 1u;
        if k == n {
            if lyap {
                let gr = renormalize(y, &ys, d0);
                if recording {
                    growth[growth_at(p - job.transient, 0u, i)] = gr;
                }
            }
            let s = status_of(y);
            if s != STATUS_OK {
                status[status_at(0u, WORD_STATUS, i)] = s;
                status[status_at(0u, WORD_FAILED_AT, i)] = p;
                break;
            }
            if recording && job.record_points != 0u {
                store_state(TO_POINTS, p - job.transient, i, y);
            }
            if recording && record_max {
                store_max(p - job.transient, i, mb, mw);
            }
            k = 0u;
            p += 1u;
            p0 = vec2<fp>(fp(0.0), fp(1.0));
        }
    }
    status[status_at(0u, WORD_DONE, i)] = g;
    store_state(TO_STATES, 0u, i, y);
    if lyap {
        store_state(TO_SHADOW, 0u, i, ys);
    }
    if record_max && k > 0u && p >= job.transient && g < total {
        store_max(p - job.transient, i, mb, mw);
    }
}

// Test entry point (`GpuBackend::probe_rhs`): member i's derivative at the
// state in `states` and the forcing phase (sin, cos) held in entries 0 and 1
// of `shadow`, written to Poincaré slot 0; checked against the CPU's.
@compute @workgroup_size(WORKGROUP_SIZE)
fn probe_rhs(@builtin(global_invocation_id) gid: vec3<u32>,
             @builtin(num_workgroups) groups: vec3<u32>) {
    let i = gid.x + gid.y * groups.x * WORKGROUP_SIZE;
    if i >= job.count {
        return;
    }
    let phase = vec2<fp>(shadow[state_at(0u, 0u, i)], shadow[state_at(0u, 1u, i)]);
    store_state(TO_POINTS, 0u, i, derivative(members[i], phase, load_state(TO_STATES, i)));
}
