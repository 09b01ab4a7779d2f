//! A scene program in a few lines: a world built in code, spun by an `update` closure, in a
//! window with an orbit camera, the shading keys and a frame-time readout.
//!
//! Run with `cargo run --release --example spinning`.

use radiant::glam::{Quat, Vec3};
use radiant::{Camera, Material, Mesh, PointLight, Shading, Transform};
use radiant_window::{App, AppError};

fn main() -> Result<(), AppError> {
    App::world("assets", |world, server| {
        let cube = server.store.meshes.insert(Mesh::cube(1.0));
        let red = (server.store.materials).insert(Material::diffuse(Vec3::new(0.8, 0.2, 0.1)));
        world.spawn((cube, red, Shading::Phong, Transform::IDENTITY));
        world.spawn((
            PointLight::new(40.0),
            Transform::from_translation(Vec3::splat(2.5)),
        ));
        let eye = Transform::looking_at(Vec3::new(0.0, 1.5, 4.0), Vec3::ZERO, Vec3::Y);
        world.spawn((Camera::default(), eye))
    })?
    .title("spinning cube")
    .run_with(|frame| {
        for (t, _) in frame.world.query_mut::<(&mut Transform, &Shading)>() {
            t.rotation = Quat::from_rotation_y(frame.time) * Quat::from_rotation_x(0.4);
        }
    })
}
