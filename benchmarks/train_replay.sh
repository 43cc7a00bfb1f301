# tiny seeded training, then a resume; prints log.csv without timing columns and weight digests
set -e
R=$1; rm -rf $R
S="robots=4 num_envs=8 hidden=32 batch_size=64 buffer_size=5000 learning_starts=400 transitions_per_update=4 eval_every_updates=100 save_every_updates=100 eval_episodes=4 shape_fraction=0.5 shapes=[circle,square] tensorboard=false coverage_bonus=1.0 exp_name=tiny runs_dir=$R"
lgpf-train --no-progress --set $S total_env_steps=1600 2>/dev/null
lgpf-train --no-progress --set $S total_env_steps=2800 2>/dev/null
python - $R/tiny <<'PY'
import csv, sys, hashlib, numpy as np, torch
d = sys.argv[1]
for r in csv.DictReader(open(d + "/log.csv")):
    print({k: v for k, v in r.items() if k not in ("cpu_minutes", "wall_s", "charts/SPS")})
st = torch.load(d + "/state.pt", weights_only=False)
for k in ("actor", "critic"):
    h = hashlib.sha256(b"".join(v.cpu().numpy().tobytes() for v in st[k].values())).hexdigest()[:16]
    print(k, h)
for tag in ("best", "latest"):
    with np.load(f"{d}/{tag}.npz") as z:
        print(tag, hashlib.sha256(b"".join(z[f].tobytes() for f in sorted(z.files) if f != "spec")).hexdigest()[:16])
PY
