#!/usr/bin/env python3
# Consistency of the reported covariances: simulates the short suite with N
# seeds, calibrates each (joint mode), and prints the NEES of the 12
# extrinsic DoF against the truth for the filtered and the smoothed
# solutions (consistent: mean 12; below: conservative; above: overconfident).
# Usage: tools/consistency.py N [BUILD_DIR]   (Python 3 with PyYAML)
import os, subprocess, yaml, math
def matT(A): return [list(r) for r in zip(*A)]
def mul(A,B): return [[sum(A[i][k]*B[k][j] for k in range(len(B))) for j in range(len(B[0]))] for i in range(len(A))]
def log_so3(R):
    c=max(-1.0,min(1.0,(R[0][0]+R[1][1]+R[2][2]-1)/2)); th=math.acos(c)
    v=[R[2][1]-R[1][2], R[0][2]-R[2][0], R[1][0]-R[0][1]]
    s=th/(2*math.sin(th)) if th>1e-9 else 0.5
    return [s*x for x in v]
def solve(P,e):
    n=len(e); A=[list(P[i])+[e[i]] for i in range(n)]
    for c in range(n):
        p=max(range(c,n),key=lambda r:abs(A[r][c])); A[c],A[p]=A[p],A[c]
        for r in range(n):
            if r!=c:
                f=A[r][c]/A[c][c]; A[r]=[a-f*b for a,b in zip(A[r],A[c])]
    return [A[i][n]/A[i][i] for i in range(n)]
res={'filtered':[], 'smoothed':[]}
import sys
seeds=range(1,int(sys.argv[1])+1)
SRC=os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BIN=os.path.join(sys.argv[2] if len(sys.argv)>2 else os.path.join(SRC,'build'),'lvicalib')
TMP=os.environ.get('TMPDIR','/tmp')+'/lvicalib_consistency'
for seed in seeds:
    d=f'{TMP}/s{seed}'
    subprocess.run(f'{BIN} simulate --scenario {SRC}/configs/sim/short_test.yaml --out {d} --force --seed {seed} --quiet',shell=True,check=True,capture_output=True)
    subprocess.run(f'{BIN} calibrate --bag {d}/data.bag --cam {d}/camchain.yaml --imu {d}/imu.yaml --target {d}/target.yaml --rig {d}/rig.yaml --out {d}/out --force --cache-dir none --quiet',shell=True,check=True,capture_output=True)
    y=yaml.safe_load(open(f'{d}/out/results.yaml')); gt=yaml.safe_load(open(f'{d}/gt.yaml'))
    for key in res:
        s=y[key]; P=s['covariance_I_C_I_L']
        e=[]
        for name in ['I_C','I_L']:
            M=s['T_'+name]; G=gt['T_'+name]
            R=[r[:3] for r in M[:3]]; Rt=[r[:3] for r in G[:3]]
            dth=log_so3(mul(matT(R),Rt)); e+=dth+[G[i][3]-M[i][3] for i in range(3)]
        x=solve(P,e); res[key].append(sum(a*b for a,b in zip(e,x)))
for k,v in res.items(): print(k,'NEES per run (12 DoF, expect 12):',[round(x,1) for x in v],'mean',round(sum(v)/len(v),1))
