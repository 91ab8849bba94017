"""CuPy peer: the hand-written CUDA kernel in cupy_kernel.cu (one thread per
member, RK4 in registers, the phase from the step index), compiled with
NVRTC through cupy.RawKernel, in f64 (checked against the reference) and in
f32 (the precision of fullcar's default GPU backend). The f32 rate is
printed last, and is the one compare.sh takes.

Usage: python cupy_peer.py MEMBERS PERIODS
       python cupy_peer.py --host-check   # the same kernel source built as host
                                          # C++ (g++) and checked, no GPU needed"""
import os
import subprocess
import sys
import tempfile
import time
import numpy as np
from model import IDX, NP, DEFAULTS, bench_params, check, derived

HERE = os.path.dirname(os.path.abspath(__file__))


def source(real):
    """The kernel source with the layout of model.py's constant rows."""
    defines = [f"#define NP {NP}", f"#define REAL {real}"]
    defines += [f"#define I_{k.upper()} {v}" for k, v in IDX.items()]
    with open(os.path.join(HERE, "cupy_kernel.cu")) as f:
        return "\n".join(defines) + "\n" + f.read()


HOST_MAIN = r"""
#include <cstdio>
#include <vector>
int main() {
    std::vector<double> P(NP);
    if (fread(P.data(), sizeof(double), NP, stdin) != NP) return 2;
    std::vector<double> Y(14, 0.0), mx(7);
    for (int i = 0; i < 14; ++i) printf("%.17g%c", Y[i], i == 13 ? '\n' : ' ');
    for (int period = 0; period < 30; ++period) {
        member(P.data(), Y.data(), mx.data(), 0, 1);
        for (int i = 0; i < 14; ++i) printf("%.17g%c", Y[i], i == 13 ? '\n' : ' ');
    }
}
"""


def host_check():
    """Builds the kernel as host C++ and checks 30 periods at 6 Hz."""
    prelude = "#include <cmath>\nusing std::copysign; using std::pow; using std::fabs;\n"
    prelude += "#define __device__\n#define HOST_CHECK 1\n"
    with tempfile.TemporaryDirectory() as d:
        src, exe = os.path.join(d, "k.cpp"), os.path.join(d, "k")
        with open(src, "w") as f:
            f.write(prelude + source("double") + HOST_MAIN)
        subprocess.run(["g++", "-O2", "-o", exe, src], check=True)
        row = derived(dict(DEFAULTS, frequency=6.0))
        out = subprocess.run([exe], input=row.astype(np.float64).tobytes(), capture_output=True,
                             check=True).stdout.decode()
    check(np.loadtxt(out.splitlines()), "cupy kernel (host build)")


def run(cp, kernel, P, periods, dtype):
    Pd = cp.asarray(P, dtype=cp.float64)
    Y = cp.zeros((P.shape[0], 14), dtype=dtype)
    out = cp.zeros((P.shape[0], 7), dtype=dtype)
    block = 128
    grid = (P.shape[0] + block - 1) // block
    kernel((grid,), (block,), (Pd, Y, out, np.int32(P.shape[0]), np.int32(periods)))
    cp.cuda.Device().synchronize()
    return Y


def main(members, periods):
    import cupy as cp
    kernels = {
        "f64": (cp.RawKernel(source("double"), "integrate"), cp.float64),
        "f32": (cp.RawKernel(source("float"), "integrate"), cp.float32),
    }
    k64, _ = kernels["f64"]
    P0 = np.array([derived(dict(DEFAULTS, frequency=6.0))])
    ends, Y = [np.zeros(14)], None
    Pd, Yd = cp.asarray(P0), cp.zeros((1, 14))
    out = cp.zeros((1, 7))
    for _ in range(30):
        k64((1,), (1,), (Pd, Yd, out, np.int32(1), np.int32(1)))
        ends.append(cp.asnumpy(Yd[0]))
    check(np.array(ends), "cupy")
    P = np.array([derived(q) for q in bench_params(members)])
    steps = int(P[:, IDX["n"]].sum()) * periods
    name = cp.cuda.runtime.getDeviceProperties(0)["name"].decode()
    for precision in ["f64", "f32"]:
        kernel, dtype = kernels[precision]
        run(cp, kernel, P[:128], 1, dtype)  # compile and load
        t0 = time.perf_counter()
        run(cp, kernel, P, periods, dtype)
        wall = time.perf_counter() - t0
        print(f"cupy: {members} members, {steps} member-steps in {wall:.3f} s: {steps / wall:.3e} "
              f"member-steps/s ({precision}, {name})")


if __name__ == "__main__":
    if sys.argv[1:] == ["--host-check"]:
        host_check()
    else:
        main(int(sys.argv[1]), int(sys.argv[2]))
