#!/usr/bin/env python3
# Hand-made mutation check of the verdict criteria: inverts each criterion in turn, runs the
# claim tests (cargo test --release -p grains-study --lib reproduce::) and reports whether they catch it
# ("killed") or not ("SURVIVED"). Restores every file afterwards. About 30 s a mutant.
import subprocess, shutil, sys
import os
root=os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
muts=[
 ('study/src/reproduce/claims.rs','verdict: if 2 * apart >= diffs.len() {','verdict: if 2 * apart < diffs.len() {'),
 ('study/src/reproduce/claims.rs','} else if d_inc * d_silo < 0.0 {','} else if d_inc * d_silo > 0.0 {'),
 ('study/src/reproduce/claims.rs','''            (Some(r), Some(s)) => match against(r.abs(), s, PSI_CORRELATION) {
                Comparison::Below => Verdict::Agrees,''','''            (Some(r), Some(s)) => match against(r.abs(), s, PSI_CORRELATION) {
                Comparison::Below => Verdict::Disagrees,'''),
 ('study/src/reproduce/claims.rs','} else if inclines.iter().all(holds) {','} else if !inclines.iter().all(holds) {'),
 ('study/src/reproduce/claims.rs','} else if dev.abs() <= tol {','} else if dev.abs() > tol {'),
 ('study/src/reproduce/claims.rs','} else if fractions.iter().all(|f| *f >= MOST_OF_THE_DOMAIN) {','} else if fractions.iter().all(|f| *f < MOST_OF_THE_DOMAIN) {'),
 ('study/src/reproduce/claims_flow.rs','''        verdict: match against(mean, err, EXTENSIONAL_PSI) {
            Comparison::Above => Verdict::Agrees,''','''        verdict: match against(mean, err, EXTENSIONAL_PSI) {
            Comparison::Above => Verdict::Disagrees,'''),
 ('study/src/reproduce/claims_flow.rs','} else if fraction < 0.01 {','} else if fraction > 0.01 {'),
 ('study/src/reproduce/claims_flow.rs','verdict: if ratio >= 0.5 {','verdict: if ratio < 0.5 {'),
 ('study/src/reproduce/claims.rs','} else if fraction >= 0.95 {','} else if fraction < 0.95 {'),
 ('study/src/reproduce/collapse.rs','} else if value + 2.0 * error < threshold {','} else if value + 2.0 * error > threshold {'),
 ('study/src/reproduce/claims_collapse.rs','''        Comparison::Below => Verdict::Agrees,
        Comparison::Above => Verdict::Disagrees,''','''        Comparison::Below => Verdict::Disagrees,
        Comparison::Above => Verdict::Agrees,'''),
 ('study/src/reproduce/claims.rs','if r.chi2_reduced > MAX_CHI2_RED {','if r.chi2_reduced <= MAX_CHI2_RED {'),
 ('study/src/reproduce/claims_collapse.rs','if a == Verdict::Agrees || b == Verdict::Agrees {','if a == Verdict::Disagrees || b == Verdict::Disagrees {'),
 ('study/src/reproduce/claims_flow.rs','let significant = finite.iter().filter(|(v, e)| v + 3.0 * e < 0.0).count();','let significant = finite.iter().filter(|(v, e)| v + 3.0 * e > 0.0).count();'),
 ('study/src/reproduce/claims_collapse.rs','    if seen == Comparison::Above && minor == Comparison::Below {','    if seen == Comparison::Below && minor == Comparison::Below {'),
 ('study/src/reproduce/stagnant.rs','    speed + 2.0 * error < STAGNANT_FRACTION * scale','    speed + 2.0 * error > STAGNANT_FRACTION * scale'),
]
results=[]
for f,old,new in muts:
    p=f"{root}/{f}"
    src=open(p).read()
    if src.count(old)!=1:
        results.append((f,old[:50],'NOT FOUND %d'%src.count(old))); continue
    open(p,'w').write(src.replace(old,new))
    try:
        r=subprocess.run(['cargo','test','--release','-p','grains-study','--lib','reproduce::'],cwd=root,capture_output=True,text=True)
        out=r.stdout+r.stderr
        status='killed (tests fail)' if r.returncode!=0 and 'test result: FAILED' in out else ('COMPILE ERROR' if r.returncode!=0 else 'SURVIVED')
    finally:
        open(p,'w').write(src)
    results.append((f,old.strip().split('\n')[-1][:60],status))
    print(results[-1],flush=True)
