#!/usr/bin/env python3
# Random free start/target pairs of a .cspace file (seeded), one line "START TARGET" of
# comma-separated grid angles each: scripts/random_free_pairs.py FILE COUNT SEED
import json, struct, random, sys
path, n, seed = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
b = open(path, 'rb').read()
hl = struct.unpack('<Q', b[8:16])[0]
h = json.loads(b[16:16+hl])
ds = (16 + hl + 63)//64*64
occ = h['sections']['occupancy']; off = ds + occ['offset']
axes = h['axes']; N = 1
for a in axes: N *= a['count']
rng = random.Random(seed)
def free(i): return not (b[off + i//8] >> (i % 8)) & 1
def angles(i):
    out = []
    for a in reversed(axes):
        out.append(a['min'] + (i % a['count'])*a['step']); i //= a['count']
    return list(reversed(out))
pairs = []
while len(pairs) < n:
    s, t = rng.randrange(N), rng.randrange(N)
    if free(s) and free(t):
        pairs.append((angles(s), angles(t)))
for s, t in pairs:
    print(','.join('%g'%x for x in s), ','.join('%g'%x for x in t))
