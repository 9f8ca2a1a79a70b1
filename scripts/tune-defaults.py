#!/usr/bin/env python3
"""How issue 13's shipped defaults were found (docs/controller.md "Tuning"): a coordinate search
over controller parameters, each candidate run through `beltforce sim sweep` with `param_write`
lines (no rebuild) on the TRAINING seeds of the bench's distinct families (realistic.scn plus the
family's overrides, as host-tools/lib/cell_sim/bench_families.cpp), scored on the ratio to the
once-tuned PID on the same seeds. The bench's test seeds (101..) judge the result, never this.

  scripts/tune-defaults.py --pid 0.2,7.68,0.4 --start '{"kp0":0.125,"ki0":7.68,...}' --keys kp0,ki0
Keys: kp0 ki0 kd0 (base gains), ap ai ad (FC1 output ranges), se sec (FC1 e / ec domain half
widths), il (i_limit), don (FC2 delta_on; delta_off = don - 1), lp (scale of lambda_p - 1), and
any parameter name with a dot (written as it is). Python 3 standard library only."""
import argparse, concurrent.futures as cf, json, math, os, re, subprocess, tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
FAM = {  # bench_families.cpp, the distinct ones
    "default": "", "stiffness_5": "stiffness_n_mm = 5\nconfigured_stiffness_n_mm = 15\nmax_total_correction_mm = 10\n",
    "stiffness_30": "stiffness_n_mm = 30\nconfigured_stiffness_n_mm = 15\n", "stiffness_60": "stiffness_n_mm = 60\nconfigured_stiffness_n_mm = 15\n",
    "deviation_0.5": "deviation_mm = 0.5\n", "deviation_1.0": "deviation_mm = 1.0\n", "feed_40": "feed_speed_mm_s = 40\n",
    "feed_60": "feed_speed_mm_s = 60\n", "cycle_12": "cycle_ms = 12\nt_s_ms = 12\n",
    "step_+50": "stiffness_step_pct = 50\nstiffness_step_at_mm = 30\n", "step_-50": "stiffness_step_pct = -50\nstiffness_step_at_mm = 30\n",
    "wear": "belt_age_s = 270\n", "edge": "edge_ramp_mm = 5\nedge_min_fraction = 0.3\n"}
WEIGHT = {f: (5 if f == "default" else 1) for f in FAM}  # the bench lists default's value 5 times
E7 = [-3, -2, -1, 0, 1, 2, 3]

def writes(p):
    w = lambda n, v: f"param_write = 0 {n} {v:.5f}"
    out = [w("control.gain_max[0]", p["kp0"] + p["ap"] + 0.001), w("control.gain_max[1]", p["ki0"] + p["ai"] + 0.001),
           w("control.gain_max[2]", p["kd0"] + p["ad"] + 0.001), w("control.gain_min[0]", -5), w("control.gain_min[1]", 0),
           w("control.gain_min[2]", -5), w("control.kp0", p["kp0"]), w("control.ki0", p["ki0"]), w("control.kd0", p["kd0"])]
    for nm, a in (("dkp", p["ap"]), ("dki", p["ai"]), ("dkd", p["ad"])):
        out += [w(f"fc1.{nm}.outputs[{i}]", a * E7[i] / 3) for i in range(7)]
    for nm, half, old in (("e", p["se"], 6), ("ec", p["sec"], 9)):  # keep every intermediate axis increasing
        order = sorted(range(7), key=lambda i: abs(i - 3), reverse=half > old)
        out += [w(f"fc1.{nm}.points[{i}]", half * E7[i] / 3) for i in order]
    out.append(w("control.i_limit", p["il"]))
    if "don" in p:
        pair = [w("control.delta_on_n", p["don"]), w("control.delta_off_n", p["don"] - 1)]
        out += pair[::-1] if p["don"] < 6 else pair
    if "lp" in p:
        out += [w(f"fc2.lambda_p.outputs[{i}]", 1 + p["lp"] * (v - 1)) for i, v in enumerate([2.2, 2.0, 1.8, 1.6, 1.4, 1.2, 1.0])]
    for k, v in p.items():
        if "." in k: out.append(f"param_write = 0 {k} {round(v) if k.endswith('cycles') else v}")
    return "\n".join(out) + "\n"

def scenario(fam, controllers, extra):
    base = os.path.join(ROOT, "host-tools/scenarios/realistic.scn")
    txt = open(base).read().replace("profile = ", "profile = " + os.path.dirname(base) + "/")
    return re.sub(r"(?m)^controllers.*$", "controllers = " + controllers, txt) + FAM[fam] + extra

def sweep(a, d, fam, controllers, extra):
    fn = os.path.join(d, fam + ".scn")
    open(fn, "w").write(scenario(fam, controllers, extra))
    r = subprocess.run([a.beltforce, "sim", "sweep", "--scenario", fn, "--seeds", str(a.seeds), "--first-seed", "1"],
                       capture_output=True, text=True)
    for line in r.stdout.splitlines():
        c = [x.strip() for x in line.strip("|").split("|")]
        if line.startswith("| ") and c[0] != "controller" and "---" not in line:
            return float(c[1]), int(c[-1].split()[0] or 0)
    return float("nan"), a.seeds

def evaluate(a, d, controllers, extra):
    with cf.ThreadPoolExecutor(a.jobs) as ex:
        return dict(zip(FAM, ex.map(lambda f: sweep(a, d, f, controllers, extra), FAM)))

def score(res, ref):  # mean -log(ratio), weighted as the bench, + a penalty under 1.05, + failures
    s = sum(WEIGHT[f] * (-math.log(max(ref[f] / rms, 1e-3)) if rms == rms else 7) for f, (rms, _) in res.items())
    s += sum(4 * WEIGHT[f] * max(0.0, math.log(rms / ref[f]) + 0.05) for f, (rms, _) in res.items() if rms == rms)
    return s / sum(WEIGHT.values()) + sum(3 * fl for _, fl in res.values())

def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--beltforce", default=os.path.join(ROOT, "build/release/bin/beltforce"))
    ap.add_argument("--pid", default="0.2,7.68,0.4", help="the once-tuned PID of the bench (Kp,Ki,Kd)")
    ap.add_argument("--start", required=True, help="JSON of the parameters (keys above)")
    ap.add_argument("--keys", required=True, help="comma list of the keys to search")
    ap.add_argument("--seeds", type=int, default=10, help="training seeds 1..N (the bench's)")
    ap.add_argument("--jobs", type=int, default=2)
    a = ap.parse_args()
    d = tempfile.mkdtemp(prefix="tune-defaults-")
    kp, ki, kd = a.pid.split(",")
    ref = {f: v[0] for f, v in evaluate(a, d, f"pid\npid_kp = {kp}\npid_ki = {ki}\npid_kd = {kd}", "").items()}
    best = json.loads(a.start)
    bs = score(evaluate(a, d, "dual", writes(best)), ref)
    print(f"start {bs:.4f} {json.dumps(best)}", flush=True)
    for step in (1.6, 1.25, 1.1):
        moved = True
        while moved:
            moved = False
            for k in a.keys.split(","):
                cands = [best[k] * step, best[k] / step] + ([0.0] if k in ("ap", "ai", "ad") else [])
                if k.endswith("cycles"): cands = [max(2, min(28, round(c))) for c in cands]
                for v in cands:
                    p = dict(best, **{k: v})
                    s = score(evaluate(a, d, "dual", writes(p)), ref)
                    if s < bs - 1e-4:
                        bs, best, moved = s, p, True
                        print(f"step {step} {k}={v:.4g} score {bs:.4f} {json.dumps(best)}", flush=True)
                        break
    res = evaluate(a, d, "dual", writes(best))
    for f, (rms, fl) in res.items():
        print(f"  {f:14s} {rms:7.3f} N (PID {ref[f]:.3f}, ratio {ref[f] / rms:.2f}) failed {fl}")
    print(f"best {bs:.4f} {json.dumps(best)}")

if __name__ == "__main__":
    main()
