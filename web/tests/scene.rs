//! The page's benchmark mesh is the benches' mesh: `BenchScene::new(n, BENCH_SEED)` equals
//! `benches/common/mod.rs`'s `scene(n, 4, 64)` (included from the main crate as it is) bit
//! for bit, so the page's figures and BENCHMARKS.md's native ones time the same data.

#[path = "../../benches/common/mod.rs"]
#[allow(clippy::all)]
mod common;

use skinning_web::{BENCH_SEED, BenchScene};

#[test]
fn bench_scene_is_the_benches_scene() {
    for n in [0, 1, 17, 1000] {
        let ours = BenchScene::new(n, BENCH_SEED).unwrap();
        let theirs = common::scene(n, 4, 64);
        let (pos, nrm, infl, palette) = ours.inputs();
        let bits = |p: &[f32]| p.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        for (a, b) in [(pos, &theirs.pos), (nrm, &theirs.nrm)] {
            assert_eq!(bits(a.x()), bits(b.x()), "n = {n}");
            assert_eq!(bits(a.y()), bits(b.y()), "n = {n}");
            assert_eq!(bits(a.z()), bits(b.z()), "n = {n}");
        }
        assert_eq!(infl.joints(), theirs.influences.joints(), "n = {n}");
        assert_eq!(bits(infl.weights()), bits(theirs.influences.weights()), "n = {n}");
        assert_eq!(palette, &theirs.palette[..], "n = {n}");
    }
}

#[test]
fn seeds_change_the_scene_and_zero_means_the_benches_seed() {
    let sum = |seed| {
        let mut s = BenchScene::new(100, seed).unwrap();
        s.skin(None).unwrap();
        s.checksum()
    };
    assert_eq!(sum(0), sum(BENCH_SEED));
    assert_ne!(sum(1), sum(2));
}
