#!/usr/bin/env bash
# The worked example end to end, as a user runs it from this folder (or a copy of it anywhere):
# design → simulate → tune → Monte Carlo → certify → reproduce → codegen. `idapbc` is the installed binary
# (`cargo install --path cli`), or the one IDAPBC names. Every output goes to out/ here.
set -euo pipefail
cd "$(dirname "$0")"
idapbc=${IDAPBC:-idapbc}
mkdir -p out
step() { echo "== $*"; }
t() { local t0=$SECONDS; "$@"; echo "   ($((SECONDS - t0)) s)" >&2; }

step "design: derive M_d, V_d, J2 and the domain from linear_cart.py, check, write linear_cart.json"
t "$idapbc" design linear_cart.py --out linear_cart.json
step "simulate the scenario (its model = linear_cart.json): the law and the plant from the file"
t "$idapbc" simulate disturbance.toml --out out --csv-every 10 --format json >out/simulate.json
step "tune case 3's integral gains (CMA-ES, 300 simulations)"
t "$idapbc" tune disturbance.toml --case 3 --budget 300 --quiet --out out/tune
step "Monte Carlo: 500 plants within ±20 %, with the catch test on the rig's supply"
t "$idapbc" montecarlo disturbance.toml --case 3 --runs 500 --spread 0.2 --catchable --quiet --out out/mc
step "the matching conditions, sampled"
t "$idapbc" verify --model linear_cart.json
step "the certificate: every condition proved over the domain, for the frictionless plant"
t "$idapbc" verify --model linear_cart.json --certify --damping none --out out/linear_cart.cert.json
step "the certificate of Proposition 2 (the integral law)"
t "$idapbc" verify --model linear_cart.json --certify --damping none --law iida --out out/linear_cart-iida.cert.json
step "the report: the scenario's runs, figure, summary and certificates, as for the shipped case studies"
t "$idapbc" reproduce disturbance.toml --out out/report
test -s out/report/report.md && test -s out/report/figures/disturbance.svg && test -s out/report/certificates/linear_cart-iida.json
step "the f32 firmware law"
t "$idapbc" codegen --model linear_cart.json --float f32 --out out/linear_cart_f32.rs
