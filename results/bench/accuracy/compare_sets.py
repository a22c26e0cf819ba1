import pyarrow.parquet as pq, sys, os
which = sys.argv[1].split(',')
cfgs = sys.argv[2].split(',')
for st in which:
    ref = pq.read_table(f'results/bench/accuracy/out/mc_{st}_ref/cases.parquet').to_pydict()
    slip = [k for k in ref if k.startswith('slip_') and k.endswith('_m')]
    forces = ['peak_coupler_force_n'] + [k for k in ref if k.startswith('peak_force_')]
    for c in cfgs:
        p = f'results/bench/accuracy/out/mc_{st}_{c}/cases.parquet'
        if not os.path.exists(p): continue
        o = pq.read_table(p).to_pydict()
        n = len(ref['status'])
        ws = max(abs(o[k][i]-ref[k][i]) for k in slip for i in range(n) if ref['status'][i]=='ok' and o['status'][i]=='ok')
        wf = max(abs(o[k][i]/ref[k][i]-1) if ref[k][i] > 0 else abs(o[k][i]) for k in ['peak_coupler_force_n'] for i in range(n) if ref['status'][i]=='ok' and o['status'][i]=='ok')
        mism = sum(1 for i in range(n) if o['status'][i] != ref['status'][i])
        bad = sum(1 for i in range(n) if o['status'][i] != 'ok')
        steps = sum(o['steps'])/n
        print(f"{st:13s} {c:14s} slip_err_mm {ws*1e3:8.4f} coupler_force_err% {wf*100:7.4f} status_mismatch {mism} not_ok {bad} (ref not ok {sum(1 for s in ref['status'] if s!='ok')}) mean_steps {steps:9.0f}")
