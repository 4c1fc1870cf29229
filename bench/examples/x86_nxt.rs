//! One shipped system on x86, ours against CasADi's C: see `idapbc_bench::x86_driver!`.
idapbc_bench::x86_driver!(nxt, idapbc_bench::systems::HALF_NXT);
