#!/usr/bin/env python3
"""Independent reference numbers for vio-eval's cross-check tests (tests/tools/eval_datasets_test.cpp).

evo and rpg_trajectory_evaluation are not installable here, so this script re-implements their
definitions from the papers with numpy only, sharing no code with the C++ library:
  * association: TUM associate.py / rpg "closest unique" match, |t_gt - (t_est + offset)| < tolerance
  * alignment: Umeyama 1991 (se3, sim3), rpg's yaw-only closed form (posyaw)
  * ATE: Zhang & Scaramuzza IROS 2018 Sec. IV-A; RPE: rpg compute_relative_error ('initial_pose'),
    sub-trajectory lengths = truncate(pct * length, 2 decimals), max_dist_diff = 0.2 * length.
Readers: duplicate timestamps keep the first pose (as vio::core::parse_trajectory does).
Usage: eval_reference_numpy.py GT EST ALIGN [TOLERANCE_S]   (run with Debian's python3-numpy)
"""
import sys
import numpy as np


def read(path):
    rows, stamped, w_first = [], True, False
    with open(path) as f:
        lines = f.readlines()
    if lines and lines[0].startswith('#') and 'q_RS_w' in lines[0]:
        w_first = True
    for ln in lines:
        s = ln.strip()
        if not s or s.startswith('#'):
            continue
        rows.append([float(v) for v in s.replace(',', ' ').split()])
    a = np.array(rows)
    if a.shape[1] == 12 and not w_first:
        stamped = False
        t = np.arange(len(a), dtype=float)
        p = a[:, [3, 7, 11]]
        R = a[:, [0, 1, 2, 4, 5, 6, 8, 9, 10]].reshape(-1, 3, 3)
        Rs = []
        for M in R:
            U, _, Vt = np.linalg.svd(M)
            Rs.append(U @ Vt)
        return t, p, np.array(Rs), stamped
    if w_first:
        t = a[:, 0] * 1e-9
        p = a[:, 1:4]
        q = a[:, [5, 6, 7, 4]]  # to x y z w
    else:
        t = a[:, 0]
        p = a[:, 1:4]
        q = a[:, 4:8]
    keep = np.concatenate([[True], np.diff(t) > 0])
    t, p, q = t[keep], p[keep], q[keep]
    q = q / np.linalg.norm(q, axis=1)[:, None]
    return t, p, np.array([quat_to_R(x) for x in q]), stamped


def quat_to_R(q):
    x, y, z, w = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def associate(t_gt, t_es, tol):
    cands = []
    j0 = 0
    for i, te in enumerate(t_es):
        lo = np.searchsorted(t_gt, te - tol - 1e-6)
        hi = np.searchsorted(t_gt, te + tol + 1e-6)
        for j in range(lo, hi):
            d = abs(t_gt[j] - te)
            if d < tol:
                cands.append((d, j, i))
    cands.sort()
    ug, ue, m = set(), set(), []
    for d, j, i in cands:
        if j not in ug and i not in ue:
            ug.add(j); ue.add(i); m.append((i, j))
    m.sort()
    return np.array([j for i, j in m]), np.array([i for i, j in m])


def align(pg, pe, kind):
    if kind == 'none':
        return 1.0, np.eye(3), np.zeros(3)
    mg, me = pg.mean(0), pe.mean(0)
    G, E = pg - mg, pe - me
    C = G.T @ E / len(pg)
    if kind == 'posyaw':
        H = E.T @ G
        th = np.arctan2(H[0, 1] - H[1, 0], H[0, 0] + H[1, 1])
        R = np.array([[np.cos(th), -np.sin(th), 0], [np.sin(th), np.cos(th), 0], [0, 0, 1]])
        s = 1.0
    else:
        U, D, Vt = np.linalg.svd(C)
        S = np.eye(3)
        if np.linalg.det(U) * np.linalg.det(Vt) < 0:
            S[2, 2] = -1
        R = U @ S @ Vt
        s = np.trace(np.diag(D) @ S) / (E * E).sum(1).mean() if kind == 'sim3' else 1.0
    return s, R, mg - s * R @ me


def angle_deg(R):
    c = np.clip((np.trace(R) - 1) / 2, -1, 1)
    return np.degrees(np.arccos(c))


def stats(v):
    v = np.asarray(v)
    return dict(rmse=np.sqrt(np.mean(v ** 2)), mean=v.mean(), median=np.median(v), std=v.std(), max=v.max())


def main():
    gt_path, es_path, kind = sys.argv[1:4]
    tol = float(sys.argv[4]) if len(sys.argv) > 4 else 0.02
    tg, pg, Rg, sg = read(gt_path)
    te, pe, Re, se = read(es_path)
    if sg:
        ig, ie = associate(tg, te, tol)
    else:
        n = min(len(tg), len(te)); ig = ie = np.arange(n)
    pg, Rg, pe, Re = pg[ig], Rg[ig], pe[ie], Re[ie]
    s, R, t = align(pg, pe, kind)
    pa = (s * (R @ pe.T)).T + t
    et = np.linalg.norm(pg - pa, axis=1)
    er = np.array([angle_deg(Rg[k].T @ R @ Re[k]) for k in range(len(pg))])
    D = np.concatenate([[0], np.cumsum(np.linalg.norm(np.diff(pg, axis=0), axis=1))])
    L = D[-1]
    print('matched %d  length_m %.9f  scale %.12f' % (len(pg), L, s))
    print('ate_t', ' '.join('%s=%.9f' % kv for kv in stats(et).items()))
    print('ate_r', ' '.join('%s=%.9f' % kv for kv in stats(er).items()))
    for pct in [0.1, 0.2, 0.3, 0.4, 0.5]:
        dist = np.trunc(pct * L * 100) / 100
        maxd = 0.2 * dist
        tp, rp = [], []
        for i in range(len(D)):  # rpg's linear scan, earliest best with strict '<'
            best, err = -1, maxd
            for j in range(i, len(D)):
                e = abs(D[j] - (D[i] + dist))
                if e < err:
                    best, err = j, e
            if best < 0:
                continue
            def T(Rm, p):
                M = np.eye(4); M[:3, :3] = Rm; M[:3, 3] = p; return M
            dg = np.linalg.inv(T(Rg[i], pg[i])) @ T(Rg[best], pg[best])
            de = np.linalg.inv(T(Re[i], pe[i])) @ T(Re[best], pe[best])
            de[:3, 3] *= s
            E = np.linalg.inv(dg) @ de
            tp.append(np.linalg.norm(E[:3, 3]) / dist * 100)
            rp.append(angle_deg(E[:3, :3]) / dist)
        if tp:
            print('rpe %.2f pairs=%d trans_pct_mean=%.9f rot_deg_per_m_mean=%.9f' % (dist, len(tp), np.mean(tp), np.mean(rp)))


if __name__ == '__main__':
    main()
