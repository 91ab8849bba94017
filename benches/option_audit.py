#!/usr/bin/env python3
"""The option audit (issue 26): for each command's small base line, add one
flag at a time and report whether the flag changes the outputs (every file
but the run records), is refused, or is accepted with the outputs the base
wrote (a candidate for an option dropped). Run from anywhere:

    python3 benches/option_audit.py target/release/fullcar [CASE ...]

Accepted with the same outputs, and why that is right (2026-12-23):
- `sweep --no-predictor`: the secant predictor starts a point only where
  two settled period-1 neighbours differ by under 1 % (PREDICT_REL); at
  the base's 0.1 Hz step it never does (at 0.001 Hz the outputs differ);
- `--min-steps 300` where dt_max already gives more steps per period;
- `sweep --precision f64` on the CPU engine, which is f64;
- `--transient 3` on `lyapunov` and `chaos-map` with `--max-periods 200`:
  the transient is when the first test comes, and these members are
  undecided at the budget either way;
- `--set frequency=…` beside a `--frequency` flag: the flag wins and says
  so on stderr (settings::own_value);
- `orbit --max-iterations 3`: the base converges in 0 iterations;
- `--follow-doublings 0` where the range has no doubling.
"""
import subprocess, os, shutil, hashlib, sys, json
B = os.path.abspath(sys.argv[1])
ROOT = os.path.join(os.environ.get('TMPDIR', '/tmp'), 'fullcar-option-audit')
shutil.rmtree(ROOT, ignore_errors=True); os.makedirs(ROOT)
def run(name, args):
    d = os.path.join(ROOT, name); os.makedirs(d)
    p = subprocess.run([B] + args, cwd=d, capture_output=True, text=True, timeout=300)
    files = {}
    for f in sorted(os.listdir(d)):
        if f.endswith('.run.json') or f.startswith('.'): continue
        files[f] = hashlib.sha256(open(os.path.join(d, f), 'rb').read()).hexdigest()
    return p.returncode, files, p.stderr.strip().splitlines()[-1:] if p.stderr else []
CASES = {
 'sweep': (['sweep','--from','3','--to','3.2','--step','0.1','--max-periods','200','--backend','cpu','--out','s.csv','-q'],
   [['--direction','up'],['--transient','3'],['--max-periods','150'],['--no-predictor'],['--serial'],['--set','k_sf=20000'],['--dt-max','5e-4'],['--min-steps','300'],['--set','frequency=3.1'],['--precision','f64'],['--initial','z_s=0.01'] ]),
 'sweep-serial': (['sweep','--from','3','--to','3.2','--step','0.1','--max-periods','200','--backend','cpu','--serial','--out','s.csv','-q'],
   [['--no-predictor'],['--transient','3'],['--direction','down']]),
 'bifurcation': (['bifurcation','--from','1.4','--to','2','--count','3','--max-periods','200','--backend','cpu','--out','b.csv','-q'],
   [['--transient','3'],['--points','5'],['--max-periods','150'],['--continuation','up'],['--states','all'],['--initial','z_s=0.01'],['--set','frequency=3'],['--set','d_n=1.1'],['--dt-max','5e-4'],['--min-steps','300']]),
 'bif-cont': (['bifurcation','--from','1.4','--to','2','--count','3','--max-periods','200','--backend','cpu','--continuation','up','--out','b.csv','-q'],
   [['--initial','z_s=0.01'],['--transient','3'],['--points','5']]),
 'chaos-map': (['chaos-map','--x','d_n:0.5:1.5:2','--y','frequency:3:4:2','--max-periods','200','--backend','cpu','--out','c.csv','-q'],
   [['--transient','3'],['--max-periods','150'],['--set','k_sf=20000'],['--set','d_n=1.1'],['--dt-max','5e-4'],['--min-steps','300']]),
 'basin': (['basin','--x','z_s:-0.05:0.05:2','--y','z_s_dot:-0.2:0.2:2','--max-periods','200','--backend','cpu','--out','ba.csv','-q'],
   [['--frequency','2.5'],['--initial','phi=0.01'],['--transient','3'],['--points','5'],['--max-periods','150'],['--set','frequency=2.5'],['--set','k_sf=20000'],['--dt-max','5e-4']]),
 'poincare': (['poincare','--frequency','2','--points','10','--backend','cpu','--out','p.csv','-q'],
   [['--transient','3'],['--points','5'],['--initial','z_s=0.01'],['--set','d_n=1.1'],['--set','frequency=3'],['--dt-max','5e-4'],['--min-steps','300']]),
 'lyapunov': (['lyapunov','--frequency','2','--max-periods','200','--backend','cpu','--out','l.json','-q'],
   [['--transient','3'],['--max-periods','150'],['--initial','z_s=0.01'],['--set','d_n=1.1'],['--set','frequency=3'],['--dt-max','5e-4'],['--min-steps','300'],['--spectrum','--spectrum-periods','40']]),
 'spectrum': (['lyapunov','--spectrum','--frequency','2','--spectrum-periods','50','--backend','cpu','--out','l.json','-q'],
   [['--transient','3'],['--spectrum-periods','40'],['--initial','z_s=0.01'],['--set','d_n=1.1'],['--dt-max','5e-4'],['--trace','t.csv']]),
 'orbit': (['orbit','--frequency','2','--out','o.json','-q'],
   [['--period','2'],['--transient','3'],['--initial','z_s=0.01'],['--max-iterations','3'],['--set','d_n=1.1'],['--set','frequency=3'],['--dt-max','5e-4'],['--min-steps','300']]),
 'continue': (['continue','--param','d_n','--from','1','--to','1.2','--out','c.csv','-q'],
   [['--period','2'],['--transient','3'],['--initial','z_s=0.01'],['--ds-max','0.01'],['--max-points','5'],['--follow-doublings','0'],['--set','frequency=3'],['--dt-max','5e-4'],['--min-steps','300'],['--backend','cpu'],['--precision','f64'],['--threads','1']]),
 'continue-vary': (['continue','--from','3','--to','3.2','--vary','d_n=1:1.1:2','--backend','cpu','--out','c.csv','-q'],
   [['--period','2'],['--transient','3'],['--initial','z_s=0.01'],['--ds-max','0.01'],['--max-points','5'],['--follow-doublings','0'],['--set','k_sf=20000'],['--dt-max','5e-4']]),
 'simulate': (['simulate','--periods','2','--out','t.csv','-q'],
   [['--frequency','3'],['--transient','1'],['--every','3'],['--initial','z_s=0.01'],['--method','adaptive'],['--set','d_n=1.1'],['--dt-max','5e-4'],['--min-steps','300'],['--derived']]),
 'simulate-road': (['simulate','--road','iso8608','--speed','10','--duration','2','--out','t.csv','-q'],
   [['--class','D'],['--seed','3'],['--gd','2e-4'],['--waviness','2.5'],['--coherence','0.5'],['--every','3'],['--initial','z_s=0.01'],['--transient','1'],['--set','d_n=1.1'],['--dt-max','5e-4'],['--method','adaptive'],['--derived'],['--frequency','3']]),
 'ride': (['ride','--speed','10','--realizations','1','--backend','cpu','--out','r.csv','-q'],
   [['--seat','0.5,0.3'],['--settle','2'],['--settle-distance','20'],['--max-time','25'],['--batch','2'],['--tolerance','0.5'],['--dt','5e-4'],['--class','D'],['--seed','3'],['--gd','2e-4'],['--waviness','2.5'],['--coherence','0.5'],['--set','d_n=1.1'],['--metric','vdv-seat','--plot','r.png'],['--realizations','2']]),
 'sensitivity': (['sensitivity','--count','3','--params','k_sf','--max-periods','200','--backend','cpu','--out','se.csv','-q'],
   [['--frequency','3'],['--scale-from','0.8'],['--scale-to','1.5'],['--transient','3'],['--max-periods','150'],['--set','d_n=1.1'],['--set','frequency=3'],['--dt-max','5e-4'],['--min-steps','300']]),
}
def with_flag(base, f):
    """The base line with flag `f`: its value replaced where the base has it."""
    b = list(base)
    if len(f) == 2 and f[0] in b:
        b[b.index(f[0]) + 1] = f[1]
        return b
    return b + f

only = sys.argv[2:] or list(CASES)
for name in only:
    base, flags = CASES[name]
    rc, files, err = run(name + '-base', base)
    if rc != 0:
        print(f'{name}: BASE FAILED {err}'); continue
    for i, f in enumerate(flags):
        rc2, files2, err2 = run(f'{name}-{i}', with_flag(base, f))
        if rc2 != 0:
            status = f'refused: {err2[0][:150] if err2 else ""}'
        elif files2 == files:
            status = 'SAME OUTPUT (dropped?)'
        else:
            status = 'changes output'
        print(f'{name} {" ".join(f)}: {status}', flush=True)
