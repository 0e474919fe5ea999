//! Noise kernels against two widely used Rust noise libraries, on the same
//! 4096 points: Perlin's improved noise in 3-D, and 6-octave fBm
//! (lacunarity 2, gain 1/2).
//!
//! - `noise` 0.9: `Perlin` (improved Perlin noise, f64) and `Fbm<Perlin>`;
//! - `fastnoise-lite` 1.1: `NoiseType::Perlin` (f32), with `FractalType::FBm`
//!   for the fractal.
//!
//! Our kernels run three ways: one call per point (`shadec f32`, the
//! scalar functions), batched on the instruction set the CPU dispatch
//! picks (`shadec f32 batch`, `kernels::noise_simd`, as the interpreter
//! calls it), and batched with the dispatch forced to AVX2 (`batch avx2`)
//! or to the scalar path (`batch scalar`, what a CPU without AVX2 runs).
//!
//! Run: `cargo bench -p shade-eval --bench noise`. Each iteration evaluates
//! all 4096 points, so the time per point is the reported time / 4096
//! (criterion also prints it as a throughput in elements per second).

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use fastnoise_lite::{FastNoiseLite, FractalType, NoiseType};
use noise::{Fbm, MultiFractal, NoiseFn, Perlin};
use shade_eval::kernels::noise::{fbm3, fbm4, noise3, noise4};
use shade_eval::kernels::noise_simd::{self, Fractal, Isa};

const POINTS: usize = 4096;

/// 4096 points uniform in [-100, 100)^3 from a fixed xorshift64* stream.
fn points() -> Vec<[f64; 3]> {
    let mut s: u64 = 0x9e37_79b9_7f4a_7c15;
    let mut next = || {
        s ^= s >> 12;
        s ^= s << 25;
        s ^= s >> 27;
        let bits = s.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11;
        -100.0 + 200.0 * (bits as f64 / (1u64 << 53) as f64)
    };
    (0..POINTS).map(|_| [next(), next(), next()]).collect()
}

/// The points as three coordinate columns (the interpreter's layout).
fn columns<R: Copy>(p: &[[R; 3]]) -> [Vec<R>; 3] {
    std::array::from_fn(|c| p.iter().map(|q| q[c]).collect())
}

fn batch_noise<R: shade_eval::kernels::Real>(isa: Isa, cols: &[Vec<R>; 3], out: &mut [R]) -> R {
    let p = [cols[0].as_slice(), cols[1].as_slice(), cols[2].as_slice()];
    match noise_simd::noise_with(isa, &p, out) {
        Ok(()) => out.iter().fold(R::ZERO, |s, &v| s + v),
        Err(_) => R::ZERO,
    }
}

/// 6-octave fBm over the columns; `footprint`: none, one for all points,
/// or one per point.
fn batch_fbm<R: shade_eval::kernels::Real>(isa: Isa, cols: &[Vec<R>; 3], footprint: Option<&[R]>, out: &mut [R]) -> R {
    let p = [cols[0].as_slice(), cols[1].as_slice(), cols[2].as_slice()];
    let (octaves, lacunarity, gain) = ([R::from_f64(6.0)], [R::TWO], [R::HALF]);
    let f = Fractal { octaves: &octaves, lacunarity: &lacunarity, gain: &gain, footprint, turbulent: false };
    match noise_simd::fractal_with(isa, &p, &f, out) {
        Ok(()) => out.iter().fold(R::ZERO, |s, &v| s + v),
        Err(_) => R::ZERO,
    }
}

fn bench_noise3(c: &mut Criterion) {
    eprintln!("noise batches dispatch to {}", Isa::detect().name());
    let p64 = points();
    let p32: Vec<[f32; 3]> = p64.iter().map(|p| p.map(|v| v as f32)).collect();
    let perlin = Perlin::new(0);
    let mut fnl = FastNoiseLite::new();
    fnl.set_noise_type(Some(NoiseType::Perlin));
    fnl.set_frequency(Some(1.0));

    let mut g = c.benchmark_group("noise3");
    g.throughput(Throughput::Elements(POINTS as u64));
    g.bench_function("shadec f32", |b| {
        b.iter(|| black_box(&p32).iter().map(|&[x, y, z]| noise3(x, y, z)).sum::<f32>())
    });
    g.bench_function("shadec f64", |b| {
        b.iter(|| black_box(&p64).iter().map(|&[x, y, z]| noise3(x, y, z)).sum::<f64>())
    });
    let (c32, c64) = (columns(&p32), columns(&p64));
    let (mut o32, mut o64) = (vec![0f32; POINTS], vec![0f64; POINTS]);
    for (name, isa) in [("batch", Isa::detect()), ("batch avx2", Isa::Avx2), ("batch scalar", Isa::Scalar)] {
        g.bench_function(format!("shadec f32 {name}"), |b| b.iter(|| batch_noise(isa, black_box(&c32), &mut o32)));
        g.bench_function(format!("shadec f64 {name}"), |b| b.iter(|| batch_noise(isa, black_box(&c64), &mut o64)));
    }
    g.bench_function("noise-rs Perlin f64", |b| b.iter(|| black_box(&p64).iter().map(|&p| perlin.get(p)).sum::<f64>()));
    g.bench_function("fastnoise-lite Perlin f32", |b| {
        b.iter(|| black_box(&p32).iter().map(|&[x, y, z]| fnl.get_noise_3d(x, y, z)).sum::<f32>())
    });
    g.finish();
}

fn bench_fbm(c: &mut Criterion) {
    let p64 = points();
    let p32: Vec<[f32; 3]> = p64.iter().map(|p| p.map(|v| v as f32)).collect();
    let fbm = Fbm::<Perlin>::new(0).set_octaves(6).set_frequency(1.0).set_lacunarity(2.0).set_persistence(0.5);
    let mut fnl = FastNoiseLite::new();
    fnl.set_noise_type(Some(NoiseType::Perlin));
    fnl.set_frequency(Some(1.0));
    fnl.set_fractal_type(Some(FractalType::FBm));
    fnl.set_fractal_octaves(Some(6));
    fnl.set_fractal_lacunarity(Some(2.0));
    fnl.set_fractal_gain(Some(0.5));

    let mut g = c.benchmark_group("fbm 6 octaves");
    g.throughput(Throughput::Elements(POINTS as u64));
    g.bench_function("shadec f32", |b| {
        b.iter(|| black_box(&p32).iter().map(|&[x, y, z]| fbm3(x, y, z, 6, 2.0, 0.5, None)).sum::<f32>())
    });
    g.bench_function("shadec f64", |b| {
        b.iter(|| black_box(&p64).iter().map(|&[x, y, z]| fbm3(x, y, z, 6, 2.0, 0.5, None)).sum::<f64>())
    });
    g.bench_function("shadec f32 with footprint", |b| {
        b.iter(|| black_box(&p32).iter().map(|&[x, y, z]| fbm3(x, y, z, 6, 2.0, 0.5, Some(1e-6))).sum::<f32>())
    });
    let (c32, c64) = (columns(&p32), columns(&p64));
    let (mut o32, mut o64) = (vec![0f32; POINTS], vec![0f64; POINTS]);
    // Footprints as a renderer's differentials give them: one per point,
    // all small enough to keep the 6 octaves (the same work as without).
    let per_point: Vec<f32> = (0..POINTS).map(|i| 1e-6 * (1.0 + (i % 17) as f32 / 17.0)).collect();
    for (name, isa) in [("batch", Isa::detect()), ("batch scalar", Isa::Scalar)] {
        g.bench_function(format!("shadec f32 {name}"), |b| b.iter(|| batch_fbm(isa, black_box(&c32), None, &mut o32)));
        g.bench_function(format!("shadec f64 {name}"), |b| b.iter(|| batch_fbm(isa, black_box(&c64), None, &mut o64)));
        g.bench_function(format!("shadec f32 {name} with footprint"), |b| {
            b.iter(|| batch_fbm(isa, black_box(&c32), Some(&[1e-6]), &mut o32))
        });
        g.bench_function(format!("shadec f32 {name} with per-point footprints"), |b| {
            b.iter(|| batch_fbm(isa, black_box(&c32), Some(&per_point), &mut o32))
        });
    }
    g.bench_function("noise-rs Fbm<Perlin> f64", |b| {
        b.iter(|| black_box(&p64).iter().map(|&p| fbm.get(p)).sum::<f64>())
    });
    g.bench_function("fastnoise-lite FBm f32", |b| {
        b.iter(|| black_box(&p32).iter().map(|&[x, y, z]| fnl.get_noise_3d(x, y, z)).sum::<f32>())
    });
    g.finish();
}

/// 4-D noise and fBm (the point and a fourth coordinate, as `noise(vec4(P,
/// time))`), ours against noise-rs's 4-D `Perlin` (fastnoise-lite has no
/// 4-D noise).
fn bench_4d(c: &mut Criterion) {
    let p64: Vec<[f64; 4]> = points().iter().map(|&[x, y, z]| [x, y, z, 0.37 * x - 0.61 * y]).collect();
    let p32: Vec<[f32; 4]> = p64.iter().map(|p| p.map(|v| v as f32)).collect();
    let perlin = Perlin::new(0);
    let cols = |p: &[[f32; 4]]| -> [Vec<f32>; 4] { std::array::from_fn(|c| p.iter().map(|q| q[c]).collect()) };
    let cols64 = |p: &[[f64; 4]]| -> [Vec<f64>; 4] { std::array::from_fn(|c| p.iter().map(|q| q[c]).collect()) };
    let (c32, c64) = (cols(&p32), cols64(&p64));
    let (mut o32, mut o64) = (vec![0f32; POINTS], vec![0f64; POINTS]);
    fn batch<R: shade_eval::kernels::Real>(isa: Isa, c: &[Vec<R>; 4], fbm: bool, out: &mut [R]) -> R {
        let p = [c[0].as_slice(), c[1].as_slice(), c[2].as_slice(), c[3].as_slice()];
        let (octaves, lacunarity, gain) = ([R::from_f64(6.0)], [R::TWO], [R::HALF]);
        let f = Fractal { octaves: &octaves, lacunarity: &lacunarity, gain: &gain, footprint: None, turbulent: false };
        let r = if fbm { noise_simd::fractal_with(isa, &p, &f, out) } else { noise_simd::noise_with(isa, &p, out) };
        match r {
            Ok(()) => out.iter().fold(R::ZERO, |s, &v| s + v),
            Err(_) => R::ZERO,
        }
    }
    let mut g = c.benchmark_group("noise4");
    g.throughput(Throughput::Elements(POINTS as u64));
    g.bench_function("shadec f32", |b| {
        b.iter(|| black_box(&p32).iter().map(|&[x, y, z, w]| noise4(x, y, z, w)).sum::<f32>())
    });
    g.bench_function("shadec f64", |b| {
        b.iter(|| black_box(&p64).iter().map(|&[x, y, z, w]| noise4(x, y, z, w)).sum::<f64>())
    });
    for (name, isa) in [("batch", Isa::detect()), ("batch avx2", Isa::Avx2)] {
        g.bench_function(format!("shadec f32 {name}"), |b| b.iter(|| batch(isa, black_box(&c32), false, &mut o32)));
        g.bench_function(format!("shadec f64 {name}"), |b| b.iter(|| batch(isa, black_box(&c64), false, &mut o64)));
    }
    g.bench_function("noise-rs Perlin f64", |b| b.iter(|| black_box(&p64).iter().map(|&p| perlin.get(p)).sum::<f64>()));
    g.finish();
    let mut g = c.benchmark_group("fbm4 6 octaves");
    g.throughput(Throughput::Elements(POINTS as u64));
    g.bench_function("shadec f32", |b| {
        b.iter(|| black_box(&p32).iter().map(|&[x, y, z, w]| fbm4(x, y, z, w, 6, 2.0, 0.5, None)).sum::<f32>())
    });
    g.bench_function("shadec f32 batch", |b| b.iter(|| batch(Isa::detect(), black_box(&c32), true, &mut o32)));
    g.bench_function("shadec f64 batch", |b| b.iter(|| batch(Isa::detect(), black_box(&c64), true, &mut o64)));
    g.finish();
}

criterion_group!(benches, bench_noise3, bench_fbm, bench_4d);
criterion_main!(benches);
