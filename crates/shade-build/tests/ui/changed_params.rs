// Written against marble.shade, compiled against a copy where `scale` is a
// vec3 and `gain` is gone.
mod shaders {
    include!(env!("SHADE_BUILD_UI_MODULE"));
}

fn main() {
    let mut params = shaders::marble::Params::default();
    params.scale = 4.0;
    params.gain = 7.0;
    let _ = bytemuck::bytes_of(&params);
}
