#!/usr/bin/python3
"""Writes a denser copy of an OBJ: every triangle split into four at its edge midpoints, N times
(the shape does not change). Made for timing large highs: the Stanford bunny twice,
`scripts/midpoint_subdivide.py tests/data/meshes/stanford-bunny.obj /tmp/bunny4.obj 2`, is a
1.1M-triangle, 41 MB OBJ. Reads only `v` and `f` lines (first three corners, position index).
Usage: midpoint_subdivide.py IN.obj OUT.obj N"""
import sys

import numpy as np


def main():
    if len(sys.argv) != 4:
        sys.exit(__doc__.splitlines()[-1])
    vertices, faces = [], []
    with open(sys.argv[1]) as f:
        for line in f:
            if line.startswith('v '):
                vertices.append([float(x) for x in line.split()[1:4]])
            elif line.startswith('f '):
                faces.append([int(t.split('/')[0]) - 1 for t in line.split()[1:4]])
    v, f = np.array(vertices), np.array(faces)
    for _ in range(int(sys.argv[3])):
        edges = np.sort(np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]]), axis=1)
        unique, inverse = np.unique(edges, axis=0, return_inverse=True)
        base = len(v)
        v = np.vstack([v, (v[unique[:, 0]] + v[unique[:, 1]]) / 2])
        m = inverse.reshape(3, -1).T + base  # per face: the midpoints of edges 01, 12, 20
        a, b, c, ab, bc, ca = f[:, 0], f[:, 1], f[:, 2], m[:, 0], m[:, 1], m[:, 2]
        f = np.vstack([np.stack(t, 1) for t in ((a, ab, ca), (ab, b, bc), (ca, bc, c), (ab, bc, ca))])
    with open(sys.argv[2], 'w') as out:
        out.write(''.join('v %.6f %.6f %.6f\n' % tuple(p) for p in v))
        out.write(''.join('f %d %d %d\n' % (x + 1, y + 1, z + 1) for x, y, z in f))
    print(len(v), 'vertices,', len(f), 'triangles')


if __name__ == '__main__':
    main()
