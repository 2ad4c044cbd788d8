import json, itertools, collections
rows=[json.loads(l) for l in open("/tmp/cal/dump.jsonl")]
ents=collections.OrderedDict()
why={c["id"]:c["why"] for c in json.load(open("/tmp/cal/labelled.json"))["captures"]}
for r in rows:
    e=ents.setdefault(r["id"], {"label":r["label"], "part":r.get("part"), "t":[]})
    if "in_frame" in r and r["known"] and r["attribute_ok"]: e["t"].append(r)
    if r.get("part"): e["part"]=r["part"]
parts=collections.defaultdict(list)
for i,e in ents.items(): parts[e["part"]].append((i,e))
def passes(t, rule, cx, cy):
    mif, mun, mext, marea = rule
    if not t["attribute_ok"] or not t["known"]: return False
    if mif>0 and (t["clipped"] or t["in_frame"]<mif): return False
    if t["unoccluded"]<mun: return False
    if t["area"]>marea: return False
    if t["extent"]<mext: return False
    if abs(t["dx"])>0.5*cx*640 or abs(t["dy"])>0.5*cy*480: return False
    return True
grid=list(itertools.product([0,0.5,0.6,0.7,0.8,0.85,0.9,0.95],[0.3,0.4,0.5,0.6,0.7,0.8],[0.08,0.1,0.12,0.15,0.18,0.2,0.25,0.3,0.35,0.4,0.5],[0.2,0.3,0.45,0.6,0.8,0.95,1.0]))
best=None
for cx in [0.4,0.45,0.5,0.55,0.6]:
  for cy in [0.4,0.45,0.5,0.55,0.6]:
    tot=0; bad=0; rules={}
    for part, es in parts.items():
        if part is None: 
            tot+=sum(1 for i,e in es if e["label"]=="reject"); continue
        bp=None
        for rule in grid:
            ag=0; b=0
            for i,e in es:
                acc=any(passes(t,rule,cx,cy) for t in e["t"])
                ag+= (acc==(e["label"]=="accept"))
                b += acc and why[i] in ("cropped","hidden")
            key=(ag - 5*b, ag)
            if bp is None or key>bp[0]: bp=(key, rule, ag, b)
        tot+=bp[2]; bad+=bp[3]; rules[part]=(bp[1], bp[2], len(es), bp[3])
    if best is None or (tot-5*bad)>best[0]: best=(tot-5*bad, tot, bad, cx, cy, rules)
print("agree", best[1], "/", len(ents), "bad", best[2], "cx", best[3], "cy", best[4])
for p,r in best[5].items(): print(p, r)
