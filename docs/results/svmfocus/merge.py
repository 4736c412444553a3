"""Merge pair.py's outputs (CSVs, and the printed rows of a log whose process was stopped) into
one runs CSV and one q CSV per curve, sorted by run and variant."""
import ast, csv, glob, os, sys
src, dst = sys.argv[1], sys.argv[2]
rows, traces = {}, {}
for log in glob.glob(f"{src}/*.log"):
    for line in open(log):
        if line.startswith("{'curve'"):
            d = ast.literal_eval(line)
            rows[(d["curve"], d["run"], d["variant"])] = {k: str(v) for k, v in d.items()}
for path in glob.glob(f"{src}/*.csv"):
    if path.endswith("-q.csv"):
        for row in csv.reader(open(path)):
            if row[0] != "curve":
                traces[(row[0], int(row[1]), row[2])] = row
    else:
        for d in csv.DictReader(open(path)):
            rows[(d["curve"], int(d["run"]), d["variant"])] = d
os.makedirs(dst, exist_ok=True)
slug = lambda c: c.replace(",", "").replace(" ", "-").lower()
for curve in sorted({k[0] for k in rows}):
    keys = sorted((k for k in rows if k[0] == curve), key=lambda k: (k[1], k[2] != "old"))
    name = {"SVM": "fig4-svm", "Logistic regression": "fig4-logreg"}.get(curve, "table1-" + slug(curve))
    with open(f"{dst}/{name}.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[keys[0]])); w.writeheader(); w.writerows(rows[k] for k in keys)
    tk = [k for k in keys if k in traces]
    if tk:
        with open(f"{dst}/{name}-q.csv", "w", newline="") as f:
            w = csv.writer(f); w.writerow(["curve", "run", "variant"] + [f"q{i + 1}" for i in range(len(traces[tk[0]]) - 3)])
            w.writerows(traces[k] for k in tk)
    print(name, len(keys), "rows,", len(tk), "traces")
