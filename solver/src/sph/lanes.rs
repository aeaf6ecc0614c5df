//! The sweeps of `operators` in the plane, four pairs at a time in AVX2
//! vectors: a step spends most of its time here. They ask for AVX2 alone,
//! which the x86-64 processors of the last decade have, AMD's Zen among
//! them (which lack AVX-512); on a processor without it the sweep goes
//! pair by pair.
//!
//! A place's partners are taken four by four: their bodies (eight
//! numbers each, `Body<2>`) come in two numbers at a time and are
//! gathered into one vector per field; the pair terms are
//! `Terms::momentum_pair`'s and `continuity_pair`'s arithmetic, operation
//! for operation, so that every lane is the number the pair-by-pair sweep
//! gives; the sums then go in pair by pair, in the same order. The last
//! one to three partners of a place go pair by pair. The sweeps are the
//! same numbers bit for bit with or without these lanes (tested in
//! `operators`).
//!
//! Each entry point returns false, having done nothing, where it does not
//! apply: not in the plane, or a processor without those features.

use super::neighbours::Chunk;
use super::operators::{Body, Sweep};

/// The momentum terms of chunk `c` (`Sweep::momentum`), if it applies.
pub fn momentum<const D: usize>(
    sweep: &Sweep<'_, D>,
    c: &Chunk,
    acc: &mut [[f64; D]],
    factors: &mut [[f64; 2]],
) -> bool {
    #[cfg(target_arch = "x86_64")]
    if let Some(plane) = avx2::Plane::of(sweep) {
        let acc = plane_slice_mut(acc);
        // SAFETY: `Plane::of` found the features.
        unsafe { plane.momentum(c, acc, factors) };
        return true;
    }
    let _ = (sweep, c, acc, factors);
    false
}

/// The density terms of chunk `c` (`Sweep::density`), if it applies.
pub fn density<const D: usize>(
    sweep: &Sweep<'_, D>,
    c: &Chunk,
    acc: &mut [f64],
    factors: &[[f64; 2]],
) -> bool {
    #[cfg(target_arch = "x86_64")]
    if let Some(plane) = avx2::Plane::of(sweep) {
        // SAFETY: `Plane::of` found the features.
        unsafe { plane.density(c, acc, factors) };
        return true;
    }
    let _ = (sweep, c, acc, factors);
    false
}

/// `[[f64; D]]` as `[[f64; 2]]`, for D = 2 (checked).
fn plane_slice_mut<const D: usize>(a: &mut [[f64; D]]) -> &mut [[f64; 2]] {
    assert_eq!(D, 2);
    // SAFETY: D = 2, so the types are the same.
    unsafe { &mut *(a as *mut [[f64; D]] as *mut [[f64; 2]]) }
}

#[cfg(target_arch = "x86_64")]
mod avx2 {
    use super::*;
    use crate::sph::operators::Terms;
    use std::arch::x86_64::*;

    /// A sweep in the plane on a processor with AVX2.
    pub struct Plane<'a> {
        sweep: Sweep<'a, 2>,
    }

    impl<'a> Plane<'a> {
        pub fn of<const D: usize>(sweep: &Sweep<'a, D>) -> Option<Self> {
            use std::arch::is_x86_feature_detected as has;
            if D != 2 || !has!("avx2") {
                return None;
            }
            // SAFETY: D = 2, so each pair of types is the same.
            let (bodies, mirrored, terms) = unsafe {
                (
                    &*(sweep.bodies as *const [Body<D>] as *const [Body<2>]),
                    &*(sweep.mirrored as *const [[f64; D]] as *const [[f64; 2]]),
                    &*(sweep.terms as *const Terms<D> as *const Terms<2>),
                )
            };
            Some(Plane {
                sweep: Sweep {
                    bodies,
                    mirrored,
                    list: sweep.list,
                    terms,
                    lanes: false,
                },
            })
        }
    }

    /// Four bodies, one vector per field.
    struct Four {
        x: [__m256d; 2],
        v: [__m256d; 2],
        density: __m256d,
        inverse_density: __m256d,
        pressure_term: __m256d,
        mass: __m256d,
    }

    /// Field pair k (numbers 2k and 2k + 1 of each body) of bodies `j`,
    /// as one vector per field: [a0 a1 a2 a3] and [b0 b1 b2 b3]. Two
    /// 128-bit loads per vector and one unpack per field: no lane-crossing
    /// shuffle, which costs Zen eight operations.
    #[inline]
    #[target_feature(enable = "avx2")]
    fn pair_of_fields(bodies: &[Body<2>], j: [usize; 4], k: usize) -> [__m256d; 2] {
        let at = |l: usize| -> *const f64 {
            let b: *const f64 = (&bodies[j[l]] as *const Body<2>).cast();
            // SAFETY: `Body<2>` is eight f64 in a row (`repr(C)`), k < 4.
            unsafe { b.add(2 * k) }
        };
        // SAFETY: two f64 from each of four bodies.
        let (even, odd) = unsafe {
            (
                _mm256_loadu2_m128d(at(2), at(0)),
                _mm256_loadu2_m128d(at(3), at(1)),
            )
        };
        [_mm256_unpacklo_pd(even, odd), _mm256_unpackhi_pd(even, odd)]
    }

    /// The bodies of places `j`.
    #[inline]
    #[target_feature(enable = "avx2")]
    fn load(bodies: &[Body<2>], j: [usize; 4]) -> Four {
        let [x0, x1] = pair_of_fields(bodies, j, 0);
        let [v0, v1] = pair_of_fields(bodies, j, 1);
        let [density, inverse_density] = pair_of_fields(bodies, j, 2);
        let [pressure_term, mass] = pair_of_fields(bodies, j, 3);
        Four {
            x: [x0, x1],
            v: [v0, v1],
            density,
            inverse_density,
            pressure_term,
            mass,
        }
    }

    /// The lanes of a vector.
    #[inline]
    #[target_feature(enable = "avx2")]
    fn lanes(v: __m256d) -> [f64; 4] {
        let mut out = [0.0; 4];
        // SAFETY: four f64 into four f64.
        unsafe { _mm256_storeu_pd(out.as_mut_ptr(), v) };
        out
    }

    impl Plane<'_> {
        /// x_i − x_j on four lanes, minimum image as `Image::wrap`.
        #[inline]
        #[target_feature(enable = "avx2")]
        fn separation(&self, i: &Body<2>, j: &Four) -> [__m256d; 2] {
            let image = &self.sweep.terms.image;
            std::array::from_fn(|a| {
                let d = _mm256_sub_pd(_mm256_set1_pd(i.position[a]), j.x[a]);
                let length = _mm256_set1_pd(image.length[a]);
                let below = _mm256_cmp_pd(d, _mm256_set1_pd(-image.half[a]), _CMP_LT_OQ);
                let above = _mm256_cmp_pd(d, _mm256_set1_pd(image.half[a]), _CMP_GT_OQ);
                _mm256_sub_pd(
                    _mm256_add_pd(d, _mm256_and_pd(below, length)),
                    _mm256_and_pd(above, length),
                )
            })
        }

        /// `Terms::momentum_pair` on four partners whose laminar velocity
        /// is `viscous`: the forces by axis and the factors.
        #[inline]
        #[target_feature(enable = "avx2")]
        fn momentum_four(
            &self,
            i: &Body<2>,
            j: &Four,
            viscous: [__m256d; 2],
        ) -> ([[f64; 4]; 2], [[f64; 4]; 2]) {
            let t = self.sweep.terms;
            let splat = _mm256_set1_pd;
            let (mul, add, sub) = (_mm256_mul_pd, _mm256_add_pd, _mm256_sub_pd);
            let s = self.separation(i, j);
            let dv = [
                sub(splat(i.velocity[0]), j.v[0]),
                sub(splat(i.velocity[1]), j.v[1]),
            ];
            let r2 = add(mul(s[0], s[0]), mul(s[1], s[1]));
            let approach = add(mul(dv[0], s[0]), mul(dv[1], s[1]));
            let r = _mm256_sqrt_pd(r2);
            let sum = add(splat(i.density), j.density);
            let soft = add(r2, splat(t.softening));
            let inverse = _mm256_div_pd(splat(1.0), mul(mul(r, soft), sum));
            let f = t.kernel.factors4(r, mul(mul(inverse, soft), sum));
            let inverse_soft = mul(mul(inverse, r), sum);
            let shrunk = mul(mul(f, r2), inverse_soft);
            let approach = _mm256_min_pd(approach, _mm256_setzero_pd());
            let pressure = _mm256_xor_pd(add(splat(i.pressure_term), j.pressure_term), splat(-0.0));
            let bulk = mul(
                mul(mul(mul(splat(t.bulk), approach), inverse_soft), splat(2.0)),
                mul(mul(inverse, r), soft),
            );
            let scalar = add(pressure, bulk);
            let laminar = mul(
                mul(
                    splat(2.0 * t.viscosity * i.inverse_density),
                    j.inverse_density,
                ),
                shrunk,
            );
            let pull = mul(scalar, f);
            let force = std::array::from_fn(|a| {
                lanes(add(
                    mul(pull, s[a]),
                    mul(laminar, sub(splat(i.velocity[a]), viscous[a])),
                ))
            });
            (force, [lanes(f), lanes(shrunk)])
        }

        /// `Sweep::momentum_chunk`, four partners at a time.
        #[target_feature(enable = "avx2")]
        pub fn momentum(&self, c: &Chunk, acc: &mut [[f64; 2]], factors: &mut [[f64; 2]]) {
            let (list, bodies) = (self.sweep.list, self.sweep.bodies);
            let (start, base, fluid) = (
                c.owners.start,
                list.slots(c.owners.clone()).start,
                list.fluid(),
            );
            for i in c.owners.clone() {
                let bi = &bodies[i];
                let mut own = [0.0; 2];
                let slots = list.fluid_slots(i);
                let mut slot = slots.start;
                while slot + 4 <= slots.end {
                    let j: [usize; 4] = std::array::from_fn(|l| list.partners()[slot + l] as usize);
                    let four = load(bodies, j);
                    let (force, f) = self.momentum_four(bi, &four, four.v);
                    let masses = lanes(four.mass);
                    for l in 0..4 {
                        let mass = masses[l];
                        let into_j = &mut acc[j[l] - start];
                        for a in 0..2 {
                            own[a] += mass * force[a][l];
                            into_j[a] -= bi.mass * force[a][l];
                        }
                        factors[slot + l - base] = [f[0][l], f[1][l]];
                    }
                    slot += 4;
                }
                let rest = slot..slots.end;
                let into = Some((&mut *acc, start));
                self.sweep
                    .momentum_slots(i, rest, &mut own, into, factors, base);
                let slots = list.wall_slots(i);
                let mut slot = slots.start;
                while slot + 4 <= slots.end {
                    let j: [usize; 4] = std::array::from_fn(|l| list.partners()[slot + l] as usize);
                    let four = load(bodies, j);
                    let viscous = std::array::from_fn(|a| {
                        _mm256_setr_pd(
                            self.sweep.mirrored[j[0] - fluid][a],
                            self.sweep.mirrored[j[1] - fluid][a],
                            self.sweep.mirrored[j[2] - fluid][a],
                            self.sweep.mirrored[j[3] - fluid][a],
                        )
                    });
                    let (force, f) = self.momentum_four(bi, &four, viscous);
                    let masses = lanes(four.mass);
                    for l in 0..4 {
                        let mass = masses[l];
                        for a in 0..2 {
                            own[a] += mass * force[a][l];
                        }
                        factors[slot + l - base] = [f[0][l], f[1][l]];
                    }
                    slot += 4;
                }
                let rest = slot..slots.end;
                self.sweep
                    .momentum_slots(i, rest, &mut own, None, factors, base);
                for a in 0..2 {
                    acc[i - start][a] += own[a];
                }
            }
        }

        /// `Terms::continuity_pair` on four partners with their factors
        /// (four [f, shrunk] pairs from `factors`), and the factors.
        #[inline]
        #[target_feature(enable = "avx2")]
        fn continuity_four(
            &self,
            i: &Body<2>,
            j: &Four,
            factors: &[[f64; 2]],
        ) -> (__m256d, __m256d) {
            let (mul, add, sub) = (_mm256_mul_pd, _mm256_add_pd, _mm256_sub_pd);
            let s = self.separation(i, j);
            let dot = add(
                mul(sub(_mm256_set1_pd(i.velocity[0]), j.v[0]), s[0]),
                mul(sub(_mm256_set1_pd(i.velocity[1]), j.v[1]), s[1]),
            );
            let pairs: &[f64] = factors[..4].as_flattened();
            // SAFETY: eight f64 from a slice of eight.
            let (a, b) = unsafe {
                (
                    _mm256_loadu_pd(pairs.as_ptr()),
                    _mm256_loadu_pd(pairs.as_ptr().add(4)),
                )
            };
            // [f0 f2 f1 f3] and [s0 s2 s1 s3], put in order.
            let f = _mm256_permute4x64_pd(_mm256_unpacklo_pd(a, b), 0b11_01_10_00);
            let shrunk = _mm256_permute4x64_pd(_mm256_unpackhi_pd(a, b), 0b11_01_10_00);
            (mul(f, dot), shrunk)
        }

        /// `Sweep::density_chunk`, four partners at a time.
        #[target_feature(enable = "avx2")]
        pub fn density(&self, c: &Chunk, acc: &mut [f64], factors: &[[f64; 2]]) {
            let (list, bodies, terms) = (self.sweep.list, self.sweep.bodies, self.sweep.terms);
            let (start, base) = (c.owners.start, list.slots(c.owners.clone()).start);
            for i in c.owners.clone() {
                let bi = &bodies[i];
                let mut own = 0.0;
                let slots = list.fluid_slots(i);
                let mut slot = slots.start;
                let (mul, add, sub) = (_mm256_mul_pd, _mm256_add_pd, _mm256_sub_pd);
                let splat = _mm256_set1_pd;
                while slot + 4 <= slots.end {
                    let j: [usize; 4] = std::array::from_fn(|l| list.partners()[slot + l] as usize);
                    let four = load(bodies, j);
                    let (continuity, shrunk) =
                        self.continuity_four(bi, &four, &factors[slot - base..]);
                    // `Terms::diffusion_pair` on the four.
                    let laplacian = mul(splat(terms.diffusion), shrunk);
                    let one = splat(1.0);
                    let to_i = mul(
                        sub(mul(splat(bi.density), four.inverse_density), one),
                        laplacian,
                    );
                    let to_j = mul(
                        sub(mul(four.density, splat(bi.inverse_density)), one),
                        laplacian,
                    );
                    let into_i = lanes(mul(four.mass, add(continuity, to_i)));
                    let into_j = lanes(mul(splat(bi.mass), add(continuity, to_j)));
                    for l in 0..4 {
                        own += into_i[l];
                        acc[j[l] - start] += into_j[l];
                    }
                    slot += 4;
                }
                let rest = slot..slots.end;
                let into = Some((&mut *acc, start));
                self.sweep
                    .density_slots(i, rest, &mut own, into, factors, base);
                let slots = list.wall_slots(i);
                let mut slot = slots.start;
                while slot + 4 <= slots.end {
                    let j: [usize; 4] = std::array::from_fn(|l| list.partners()[slot + l] as usize);
                    let four = load(bodies, j);
                    let (continuity, _) = self.continuity_four(bi, &four, &factors[slot - base..]);
                    for into_i in lanes(mul(four.mass, continuity)) {
                        own += into_i;
                    }
                    slot += 4;
                }
                let rest = slot..slots.end;
                self.sweep
                    .density_slots(i, rest, &mut own, None, factors, base);
                acc[i - start] += own;
            }
        }
    }
}
