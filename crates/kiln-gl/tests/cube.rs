//! Cube maps: a complete chain uploads; an incomplete one, or a face of the wrong size, is
//! refused naming what is wrong (GLES2 would sample an incomplete mipmapped cube as black).

use kiln_gl::{CubeTexels, HeadlessContext, TextureCube};

fn chain(size: u32, levels: usize) -> Vec<Vec<u8>> {
    (0..levels).map(|k| vec![128u8; ((size >> k).max(1) * (size >> k).max(1) * 4) as usize]).collect()
}

fn faces(data: &[Vec<u8>]) -> Vec<[CubeTexels<'_>; 6]> {
    data.iter().map(|d| [CubeTexels::Rgba8(d); 6]).collect()
}

#[test]
fn complete_chains_upload_and_incomplete_ones_are_refused() {
    let ctx = HeadlessContext::new().expect("a headless GLES2 context");
    let gl = ctx.gl();
    let full = chain(8, 4);
    let cube = TextureCube::new(gl, 8, &faces(&full)).expect("8, 4, 2, 1");
    assert_eq!((cube.size, cube.levels), (8, 4));
    cube.bind(3);
    let short = chain(8, 3);
    let err = TextureCube::new(gl, 8, &faces(&short)).err().expect("three levels of 8 are not a chain").to_string();
    assert!(err.contains("needs a power-of-two side and 4 levels, got 3"), "{err}");
    let mut wrong = chain(8, 4);
    wrong[2].truncate(4);
    let err = TextureCube::new(gl, 8, &faces(&wrong)).err().expect("a 1x1 face on level 2").to_string();
    assert!(err.contains("cube level 2 face 0 holds 1 texels, expected 2x2"), "{err}");
    assert!(TextureCube::new(gl, 12, &faces(&chain(12, 4))).is_err(), "a side of 12 is not a power of two");
    assert_eq!(kiln_gl::check_errors(gl, || "cube uploads".into()).map_err(|e| e.to_string()), Ok(()));
}
