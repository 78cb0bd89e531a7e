#!/usr/bin/python3
"""The shear band of a multiscale run from its Gauss-point fields (gauss.pvd, deal.II's
compressed VTU), and where the normalised macro and meso W2 are <= 0 relative to it.

Per frame: the shear strain gamma = sqrt((exx - eyy)^2 + (2 exy)^2) of every point's strain
increment since the previous frame (a band forms in the increments before it shows in the
total strain); the band is the points with gamma above half its largest value; its centre line is the gamma-weighted
principal axis of those points. Printed: the band's share of the points, its width across the
line (2 x the weighted rms distance), its angle to the horizontal, the ratio of the largest
gamma to the median, and for each W2 the share of points <= 0 inside and outside the band and
the mean distance of the W2 <= 0 points to the line.
Usage: gauss_band.py RUN   (RUN/gauss.pvd must exist; one frame per Output/Field interval)"""
import base64, re, struct, sys, zlib
import numpy as np

def read_array(text):
    raw = base64.b64decode(text.strip()[:24])  # header: blocks, block size, last size, 1 size
    n = struct.unpack("<I", raw[:4])[0]
    head_len = 4 * (3 + n)
    head_b64 = (head_len + 2) // 3 * 4
    head = base64.b64decode(text.strip()[:head_b64])
    sizes = struct.unpack("<%dI" % (3 + n), head[:head_len])[3:]
    data = base64.b64decode(text.strip()[head_b64:])
    out, pos = b"", 0
    for s in sizes:
        out += zlib.decompress(data[pos:pos + s]); pos += s
    return out

def read_vtu(path):
    xml = open(path).read()
    fields = {}
    for m in re.finditer(r'<DataArray type="Float(32|64)"( Name="([^"]*)")?( NumberOfComponents="(\d+)")? format="binary">\s*([^<]*)</DataArray>', xml):
        bits, name, comps, body = m.group(1), m.group(3), int(m.group(5) or 1), m.group(6)
        a = np.frombuffer(read_array(body), dtype=np.float32 if bits == "32" else np.float64)
        fields[name or "points"] = a.reshape(-1, comps) if comps > 1 else a
    return fields

def read_frame(pvtu):
    import os
    d = os.path.dirname(pvtu)
    pieces = re.findall(r'<Piece Source="([^"]*)"', open(pvtu).read())
    parts = [read_vtu(os.path.join(d, p)) for p in pieces]
    return {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}

def band(f, prev):
    x = f["points"][:, :2].astype(float)
    d = {k: f[k] - (prev[k] if prev is not None else 0) for k in ("eps_xx", "eps_yy", "eps_xy")}
    g = np.sqrt((d["eps_xx"] - d["eps_yy"]) ** 2 + (2 * d["eps_xy"]) ** 2)
    inb = g > 0.5 * g.max()
    w = g[inb]; c = (x[inb] * w[:, None]).sum(0) / w.sum()
    cov = np.cov((x[inb] - c).T, aweights=w)
    vals, vecs = np.linalg.eigh(cov)
    t = vecs[:, 1]; nrm = np.array([-t[1], t[0]])
    dist = np.abs((x - c) @ nrm)
    width = 2 * np.sqrt((w * dist[inb] ** 2).sum() / w.sum())
    angle = np.degrees(np.arctan2(t[1], t[0])) % 180
    return g, inb, dist, width, angle

run = sys.argv[1]
frames = re.findall(r'timestep="([^"]*)"[^>]*file="([^"]*gauss[^"]*)"', open(run + "/gauss.pvd").read())
print("strain_%  band_share  width_m  angle_deg  gmax/gmedian  | macro<=0: in  out  dist_m | meso_weber<=0: in  out  dist_m")
prev = None
for t, f in frames:
    fr = read_frame(run + "/" + f)
    # the same points in every frame, matched by position (each rank writes its own piece)
    order = np.lexsort((fr["points"][:, 1], fr["points"][:, 0]))
    fr = {k: v[order] for k, v in fr.items()}
    g, inb, dist, width, angle = band(fr, prev)
    prev = fr
    row = "%.2f  %.3f  %.4f  %.1f  %.2f" % (100 * float(t), inb.mean(), width, angle, g.max() / np.median(g))
    for key in ("W2_macro_normalised", "W2_meso_weber_normalised"):
        if key not in fr: row += "  |  -"; continue
        neg = fr[key] <= 0
        row += "  |  %.3f  %.3f  %s" % (neg[inb].mean(), neg[~inb].mean(),
                                         "%.4f" % dist[neg].mean() if neg.any() else "-")
    print(row)
