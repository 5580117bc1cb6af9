#!/usr/bin/env python3
"""Where the non-hex volume of a final mesh sits: how many input quads carry a hex or a pyramid,
and the tets' and pyramids' volume by the distance of their centroids from the nearest surface
node, in mean surface edges h.

Usage: nonhex_depth.py SURFACE.obj VOLUME.vtu (needs numpy and meshio: the check_mesh venv).
Reference figures only: no test runs it.
"""
import sys, numpy as np, meshio
surf, vol = sys.argv[1], sys.argv[2]
V=[];F=[]
for line in open(surf):
    p=line.split()
    if not p: continue
    if p[0]=='v': V.append([float(x) for x in p[1:4]])
    elif p[0]=='f': F.append([int(t.split('/')[0])-1 for t in p[1:]])
V=np.array(V)
m=meshio.read(vol)
P=m.points
# map surface nodes to volume nodes by coords
key={tuple(np.round(p,9)):i for i,p in enumerate(P)}
sv=[key.get(tuple(np.round(v,9))) for v in V]
faces={}
for cb in m.cells:
    if cb.type=='pyramid':
        for c in cb.data:
            faces[frozenset(c[:4])]='pyramid'
    if cb.type=='hexahedron':
        for c in cb.data:
            for f in [(0,1,2,3),(4,5,6,7),(0,1,5,4),(1,2,6,5),(2,3,7,6),(3,0,4,7)]:
                faces[frozenset(c[list(f)])]='hex'
cnt={'hex':0,'pyramid':0,None:0}
for f in F:
    k=frozenset(sv[i] for i in f)
    cnt[faces.get(k)]+=1
print("input quads on hexes / pyramids / other:", cnt)
# non-hex volume by distance to surface (use distance from cell centroid to nearest surface node, in units of mean edge)
edges=[np.linalg.norm(V[f[i]]-V[f[(i+1)%4]]) for f in F for i in range(4)]
h=np.mean(edges)

SP=V
def tetvol(a,b,c,d): return abs(np.einsum('ij,ij->i', np.cross(b-a,c-a), d-a))/6
bins=np.zeros(8); tot=0
for cb in m.cells:
    if cb.type not in ('tetra','pyramid'): continue
    c=cb.data
    cent=P[c].mean(axis=1)
    if cb.type=='tetra':
        vol_=tetvol(P[c[:,0]],P[c[:,1]],P[c[:,2]],P[c[:,3]])
    else:
        vol_=tetvol(P[c[:,0]],P[c[:,1]],P[c[:,2]],P[c[:,4]])+tetvol(P[c[:,0]],P[c[:,2]],P[c[:,3]],P[c[:,4]])
    # distance to nearest surface node, chunked
    d=np.empty(len(cent))
    for i in range(0,len(cent),2000):
        dd=np.linalg.norm(cent[i:i+2000,None,:]-SP[None,:,:],axis=2).min(axis=1)
        d[i:i+2000]=dd
    b=np.minimum((d/h).astype(int),7)
    np.add.at(bins,b,vol_)
    tot+=vol_.sum()
print("mean edge h=%.3f; non-hex volume %.4f; by distance of centroid to nearest surface node (in h):"%(h,tot))
for i,v in enumerate(bins): print("  %d-%s h: %.4f (%.1f%%)"%(i, i+1 if i<7 else 'inf', v, 100*v/tot))
