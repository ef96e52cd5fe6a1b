#!/usr/bin/python3
# creases.py MODEL.stl LO HI H: the two-facet edges whose facet normals differ by LO..HI degrees, and for each the
# narrower of its two facets' planes (a walk over the facets within 1 degree of that facet's normal, within 3 H of
# the edge), in units of H (a walk stops past 2 H: larger values are lower bounds): what the wide-crease rule of
# detect_features looks at (session 19; docs/mesher.md).
import numpy as np, struct, sys, re, collections
def load(p):
    d=open(p,'rb').read()
    if d[:5]==b'solid' and b'facet' in d[:300]:
        v=np.array([float(x) for t in re.findall(rb'vertex\s+(\S+)\s+(\S+)\s+(\S+)',d) for x in t]).reshape(-1,3,3)
    else:
        n=struct.unpack('<I',d[80:84])[0]
        a=np.frombuffer(d[84:84+n*50],dtype=np.dtype([('n','<f4',3),('v','<f4',(3,3)),('a','<u2')])); v=a['v'].astype(float)
    P,inv=np.unique(v.reshape(-1,3),axis=0,return_inverse=True)
    return P, inv.reshape(-1,3)
P,T=load(sys.argv[1]); lo,hi=float(sys.argv[2]),float(sys.argv[3]); h=float(sys.argv[4])
N=np.cross(P[T[:,1]]-P[T[:,0]],P[T[:,2]]-P[T[:,0]]); A=np.linalg.norm(N,axis=1); N=N/np.maximum(A,1e-300)[:,None]
E=collections.defaultdict(list)
for f,t in enumerate(T):
    for k in range(3):
        a,b=t[k],t[(k+1)%3]; E[(min(a,b),max(a,b))].append(f)
adj=collections.defaultdict(list)
for e,fs in E.items():
    if len(fs)==2: adj[fs[0]].append(fs[1]); adj[fs[1]].append(fs[0])
def width(f,e):
    # flood coplanar (1 deg) region from f, distance of its vertices from line e, capped at 2h
    p0,p1=P[e[0]],P[e[1]]; d=(p1-p0)/np.linalg.norm(p1-p0)
    seen={f}; st=[f]; best=0
    while st:
        g=st.pop()
        for v in T[g]:
            w=P[v]-p0; dist=np.linalg.norm(w-np.dot(w,d)*d); best=max(best,dist)
        if best>=2*h: return best
        for q in adj[g]:
            if q not in seen and np.dot(N[q],N[f])>np.cos(np.radians(1)):
                c=P[T[q]].mean(0)-p0
                if np.linalg.norm(c-np.dot(c,d)*d) < 3*h: seen.add(q); st.append(q)
    return best
hist=collections.Counter(); wide=0; n=0; ws=[]
for e,fs in E.items():
    if len(fs)!=2: continue
    ang=np.degrees(np.arccos(np.clip(np.dot(N[fs[0]],N[fs[1]]),-1,1)))
    if lo<=ang<hi:
        n+=1; w=min(width(fs[0],e),width(fs[1],e)); ws.append(w/h)
ws=np.array(ws)
print(sys.argv[1].split('/')[-1], 'creases in [%g,%g): %d'%(lo,hi,n), 'width/h quantiles', np.round(np.quantile(ws,[0,0.1,0.5,0.9,1]),2) if n else '', 'share >= 0.5:', round(float((ws>=0.5).mean()),3) if n else '', '>=1:', round(float((ws>=1).mean()),3) if n else '')
