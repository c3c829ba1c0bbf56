//! What this machine can do, measured (the inputs of docs/performance.md's limit): f64
//! multiply+add throughput as the plain build vectorises it (SSE2, 2 lanes) and with AVX-512
//! (8 lanes, where the CPU has it), and read bandwidth from L1-, L2- and memory-sized arrays.
//! `cargo bench -p grains --bench machine`; divan prints rates (items = flops, bytes = bytes).

use divan::counter::{BytesCount, ItemsCount};
use divan::{black_box, Bencher};

fn main() {
    divan::main();
}

const ROUNDS: usize = 4096;
/// Chains for 16 registers of 2 lanes (plain build) and for 16 of 8 lanes (AVX-512).
const PLAIN_CHAINS: usize = 32;
const AVX512_CHAINS: usize = 128;

/// `C` independent multiply+add recurrences held in registers: enough chains in flight that
/// the rate is the FP ports' throughput, not one chain's latency (no FMA: Rust never
/// contracts a * b + c).
#[inline(always)]
fn mul_add_chains<const C: usize>(seed: f64) -> [f64; C] {
    let mut acc = [0.0f64; C];
    for (l, a) in acc.iter_mut().enumerate() {
        *a = seed + l as f64;
    }
    for _ in 0..ROUNDS {
        for a in acc.iter_mut() {
            *a = *a * 0.999_999 + 1e-9;
        }
    }
    acc
}

#[divan::bench]
fn flops_plain_build(bencher: Bencher) {
    bencher
        .counter(ItemsCount::new(2 * PLAIN_CHAINS * ROUNDS))
        .bench_local(|| mul_add_chains::<PLAIN_CHAINS>(black_box(1.0)));
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn mul_add_chains_avx512(seed: f64) -> [f64; AVX512_CHAINS] {
    mul_add_chains::<AVX512_CHAINS>(seed)
}

/// The same recurrences compiled for AVX-512 (skipped on a CPU without it).
#[divan::bench]
fn flops_avx512(bencher: Bencher) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx512f") {
        bencher
            .counter(ItemsCount::new(2 * AVX512_CHAINS * ROUNDS))
            // SAFETY: the CPU was just checked to have AVX-512F.
            .bench_local(|| unsafe { mul_add_chains_avx512(black_box(1.0)) });
    }
}

/// Read bandwidth: sums an array of `BYTES` (32 KiB ~ L1, 1 MiB ~ L2, 256 MiB ~ memory) with
/// 16 accumulators, so the adds keep up with the loads.
#[divan::bench(consts = [32 << 10, 1 << 20, 256 << 20])]
fn read_bandwidth<const BYTES: usize>(bencher: Bencher) {
    let v = vec![1.0f64; BYTES / 8];
    bencher.counter(BytesCount::new(BYTES)).bench_local(|| {
        let mut acc = [0.0f64; 16];
        for c in black_box(&v).chunks_exact(16) {
            for (a, x) in acc.iter_mut().zip(c) {
                *a += *x;
            }
        }
        black_box(acc)
    });
}
