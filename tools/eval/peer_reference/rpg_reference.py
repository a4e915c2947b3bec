#!/usr/bin/env python3
"""Reference numbers from rpg_trajectory_evaluation's own code (not part of the build or the tests).

usage: rpg_reference.py RPG_CHECKOUT WORK_DIR < pairs.txt > rpg_reference.json
pairs.txt lines: NAME GT_FILE EST_FILE ALIGN_TYPE. Each pair is copied into WORK_DIR/NAME as rpg's
stamped_groundtruth.txt / stamped_traj_estimate.txt / eval_cfg.yaml and run through rpg's Trajectory
class (association, alignment, compute_absolute_error, compute_relative_errors at its default
10..50 % sub-trajectory lengths). colorama (console colours only) is stubbed out.
"""
import sys, os, shutil, json, types
RPG, WORK = sys.argv[1], sys.argv[2]
sys.modules['colorama'] = types.SimpleNamespace(init=lambda **k: None, Fore=types.SimpleNamespace(RED='', GREEN='', YELLOW='', BLUE=''))
sys.path.insert(0, os.path.join(RPG, 'src', 'rpg_trajectory_evaluation'))
import io, contextlib
from trajectory import Trajectory
import numpy as np
out = {}
for line in sys.stdin:
    name, gt, est, align = line.split()
    d = os.path.join(WORK, name); shutil.rmtree(d, ignore_errors=True); os.makedirs(d)
    shutil.copy(gt, os.path.join(d, 'stamped_groundtruth.txt'))
    shutil.copy(est, os.path.join(d, 'stamped_traj_estimate.txt'))
    with open(os.path.join(d, 'eval_cfg.yaml'), 'w') as f: f.write('align_type: %s\nalign_num_frames: -1\n' % align)
    with contextlib.redirect_stdout(io.StringIO()):
        t = Trajectory(d)
        t.compute_absolute_error()
        t.compute_relative_errors()
    a = t.abs_errors
    r = []
    for dist in t.preset_boxplot_distances:
        e = t.rel_errors[dist]
        r.append({'distance_m': dist, 'translation_pct_mean': float(np.mean(e['rel_trans_perc'])),
                  'rotation_deg_per_m_mean': float(np.mean(e['rel_rot_deg_per_m'])), 'n': len(e['rel_trans_perc'])})
    out[name] = {'matched': int(len(t.p_es)), 'length_m': float(t.traj_length),
                 'ate_trans_rmse': float(a['abs_e_trans_stats']['rmse']), 'ate_trans_mean': float(a['abs_e_trans_stats']['mean']),
                 'ate_trans_median': float(a['abs_e_trans_stats']['median']), 'ate_trans_max': float(a['abs_e_trans_stats']['max']),
                 'ate_rot_rmse': float(a['abs_e_rot_stats']['rmse']), 'scale': float(t.scale), 'rpe': r}
print(json.dumps(out, indent=1))
