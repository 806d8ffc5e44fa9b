"""CPU against CUDA on the lent machine: the features merged since the last lease, one scene each (metrics.json)."""
import json, os, subprocess, sys, time
OUT = os.environ["OUT"]
SCENES = [
    ("impedance_1d", ["-m", "scenarios.impedance_wall", "--impedance", "0.5", "--angle", "0"], "reflection_coefficient"),
    ("impedance_2d", ["-m", "scenarios.impedance_wall", "--impedance", "2", "--angle", "45"], "reflection_coefficient"),
    ("piston", ["-m", "scenarios.piston", "--displacement", "10"], "rms_error_rel"),
    ("moving_wall", ["-m", "scenarios.moving_wall", "--mach", "0.1"], "f_reflected_hz"),
    ("interface_order4", ["-m", "scenarios.interface", "--order", "4", "--ppw", "20"], "R_error"),
    ("pulse_order4", ["-m", "scenarios.periodic_pulse", "--dim", "2", "--dx", "0.125", "--order", "4"], "rms_error_rel"),
    ("moving_source_2d", ["-m", "scenarios.moving_source", "--dim", "2", "--mach", "0.3"], "rms_error_rel"),
    ("disc_release", ["-m", "scenarios.disc_room", "--wall", "release", "--ppw", "20", "--cfl", "1.6"], "max_rel_error"),
    ("room_rir", ["-m", "warp_acoustics.command", "run", "examples/room_rir.toml", "--rir", "--rir-fs", "16000"], "t30_s"),
]
only = sys.argv[1:]
rows = []
for name, args, key in SCENES:
    if only and name not in only:
        continue
    row = {"scene": name, "command": " ".join(args), "key": key}
    for dev in ("cpu", "cuda:0"):
        out = os.path.join(OUT, name, dev.replace(":", ""))
        t0 = time.time()
        p = subprocess.run([sys.executable] + args + ["--device", dev, "--out", out], capture_output=True, text=True, timeout=400)
        row[dev] = {"rc": p.returncode, "wall_s": round(time.time() - t0, 2), "tail": (p.stdout + p.stderr)[-600:]}
        try:
            m = json.load(open(os.path.join(out, "metrics.json")))
            row[dev]["value"] = m.get(key)
            row[dev]["metrics"] = {k: v for k, v in m.items() if isinstance(v, (int, float)) and not isinstance(v, bool)}
        except Exception as e:
            row[dev]["value"] = f"no metrics: {e}"
    a, b = row["cpu"].get("metrics", {}), row["cuda:0"].get("metrics", {})
    diffs = {k: abs(a[k] - b[k]) / max(abs(a[k]), 1e-300) for k in a if k in b and "time" not in k and not k.endswith("_s")}
    row["largest_rel_diff"] = max(diffs.items(), key=lambda kv: kv[1]) if diffs else None
    rows.append(row)
    print(name, "cpu", row["cpu"]["rc"], row["cpu"].get("value"), row["cpu"]["wall_s"], "| cuda", row["cuda:0"]["rc"],
          row["cuda:0"].get("value"), row["cuda:0"]["wall_s"], "| max rel diff", row["largest_rel_diff"], flush=True)
    json.dump(rows, open(os.path.join(OUT, "gpu_check.json"), "w"), indent=1)
