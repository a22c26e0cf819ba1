# Accuracy set beyond the paper cases: Monte Carlo studies run with `run` at the same seed
# (identical inputs per case id), each solver against RK4 at 1e-6 s.
import subprocess, sys, time, os
B='target/release/railimpact'
studies = {'gondola': ('studies/gondola_double_stack_mc.toml', 1000),
           'sec_friction': ('studies/securement_friction.toml', 200),
           'sec_top_over': ('studies/securement_top_over.toml', 200),
           'sec_direct': ('studies/securement_direct.toml', 200),
           'sec_blocking': ('studies/securement_blocking.toml', 200)}
configs = {'ref': ['solver.method="rk4"','solver.step_s=1e-6'],
           'rk4_1e-5': ['solver.method="rk4"','solver.step_s=1e-5'],
           'rk4_1e-4': ['solver.method="rk4"','solver.step_s=1e-4'],
           'rk4_5e-5': ['solver.method="rk4"','solver.step_s=5e-5'],
           'rk4_2e-4': ['solver.method="rk4"','solver.step_s=2e-4'],
           'rk4_2e-5': ['solver.method="rk4"','solver.step_s=2e-5'],
           'adaptive': ['solver.method="adaptive"'],
           'adaptive_1e-4': ['solver.method="adaptive"','solver.tolerance_m=1e-4'],
           'adaptive_1e-5': ['solver.method="adaptive"','solver.tolerance_m=1e-5'],
           'adaptive_1e-6': ['solver.method="adaptive"','solver.tolerance_m=1e-6']}
which = sys.argv[1].split(',') if len(sys.argv) > 1 else list(studies)
cfgs = sys.argv[2].split(',') if len(sys.argv) > 2 else list(configs)
for st in which:
    path, n = studies[st]
    for c in cfgs:
        os.makedirs('results/bench/accuracy/out', exist_ok=True)
        out = f'results/bench/accuracy/out/mc_{st}_{c}'
        if os.path.exists(out + '/cases.parquet') and c == 'ref':
            continue
        t0 = time.time()
        subprocess.run([B,'run',path,'--samples',str(n),'--seed','2026','--threads','2','--quiet','--out',out] + sum([['--set',s] for s in configs[c]],[]), check=True, cwd='.')
        print(st, c, f'{time.time()-t0:.2f} s', flush=True)
