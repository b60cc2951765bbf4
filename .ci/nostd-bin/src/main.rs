//! A bare-metal binary that skins a small mesh with `skinning` and no `std`, no
//! allocator: if this links for thumbv7em-none-eabihf, the crate is really `no_std`.
#![no_std]
#![no_main]

use core::hint::black_box;
use glam::{Affine3A, Quat, Vec3, Vec3A};
use skinning::skeleton::ArticulatedBody;
use skinning::*;

const PARENTS: [Option<u16>; 3] = [None, Some(0), Some(1)];

fn run() -> f32 {
    let pivots = [Vec3A::ZERO, Vec3A::new(0.0, 1.0, 0.0), Vec3A::new(0.0, 2.0, 0.0)];
    let body = match ArticulatedBody::new(&PARENTS, &pivots) {
        Ok(b) => b,
        Err(_) => return f32::NAN,
    };
    let rotations = [Vec3A::ZERO, Vec3A::new(0.0, 0.0, black_box(0.5)), Vec3A::new(0.3, 0.0, 0.0)];
    let mut world = [Affine3A::IDENTITY; 3];
    let mut palette = [JointMatrix::IDENTITY; 3];
    let root = Affine3A::from_rotation_translation(Quat::IDENTITY, Vec3::ZERO);
    if body.compute_palette(&rotations, root, &mut world, &mut palette).is_err() {
        return f32::NAN;
    }
    let x = black_box([0.0f32, 0.1, 0.0, 0.1, 0.0, 0.1]);
    let y = black_box([0.0f32, 0.5, 1.0, 1.5, 2.0, 2.5]);
    let z = [0.0f32; 6];
    let j0 = [0u8, 0, 1, 1, 2, 2];
    let j1 = [1u8, 1, 2, 2, 2, 2];
    let w0 = [Unorm8(255), Unorm8(200), Unorm8(255), Unorm8(128), Unorm8(255), Unorm8(255)];
    let w1 = [Unorm8(0), Unorm8(55), Unorm8(0), Unorm8(127), Unorm8(0), Unorm8(0)];
    let infl = match Influences::new(&[&j0, &j1], &[&w0, &w1], 3, WeightSumPolicy::DEFAULT) {
        Ok(i) => i,
        Err(_) => return f32::NAN,
    };
    let (mut ox, mut oy, mut oz) = ([0f32; 6], [0f32; 6], [0f32; 6]);
    let (Ok(p), Ok(o)) =
        (Vec3Planes::new(&x, &y, &z), Vec3PlanesMut::new(&mut ox, &mut oy, &mut oz))
    else {
        return f32::NAN;
    };
    let mut out = SkinOutput::new(o);
    match skin(&palette, &infl, &SkinInput::new(p), &mut out, SkinOptions::default()) {
        Ok(()) => ox.iter().chain(&oy).sum(),
        Err(_) => f32::NAN,
    }
}

/// Entry point (the reset handler a bare-metal runtime would call).
#[unsafe(no_mangle)]
pub extern "C" fn _start() -> ! {
    let r = run();
    black_box(r);
    loop {
        core::hint::spin_loop();
    }
}

#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    loop {
        core::hint::spin_loop();
    }
}
