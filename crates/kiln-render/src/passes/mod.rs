//! One module per pass, each with its shaders beside it. A pass owns its programs and issues
//! the draws for one job of the frame; the frame's plan says when each runs.
//!
//! Every program is first a [`ProgramRecipe`]: its `#define`s and the named source chunks of
//! each stage. [`ProgramRecipe::compose`] turns it into source with `kiln_gl::compose_source`;
//! a client outside Rust (the WebGL page of `kiln web`) composes the same recipe from the same
//! chunks with the same rule, so the sources are shared by construction, never copied.

pub mod fullscreen;
pub mod probes;
pub mod shadow_volume;
pub mod surface;

use crate::shaders::Chunk;
use kiln_gl::{compose_source_with_extensions, ShaderStage};

/// One buildable program variant, fully composed.
pub struct VariantSource {
    /// A readable name (shader errors and the validation test name it).
    pub name: String,
    /// The vertex shader's full source.
    pub vertex: String,
    /// The fragment shader's full source.
    pub fragment: String,
    /// Attribute locations to bind before linking.
    pub attributes: &'static [(u32, &'static str)],
}

/// A program before composition: what [`kiln_gl::compose_source`] takes for each stage.
#[derive(Clone, Debug, PartialEq)]
pub struct ProgramRecipe {
    /// A readable name (shader errors and the validation test name it).
    pub name: String,
    /// `#define NAME VALUE` lines, in order, shared by both stages.
    pub defines: Vec<(String, String)>,
    /// GLSL extensions the fragment stage requires (`#extension NAME : require`, first).
    pub extensions: Vec<&'static str>,
    /// The vertex stage's chunks, in order.
    pub vertex: Vec<Chunk>,
    /// The fragment stage's chunks, in order.
    pub fragment: Vec<Chunk>,
    /// Attribute locations to bind before linking.
    pub attributes: &'static [(u32, &'static str)],
}

impl ProgramRecipe {
    /// A recipe with no defines.
    pub fn plain(name: &str, vertex: &[Chunk], fragment: &[Chunk], attributes: &'static [(u32, &'static str)]) -> Self {
        Self {
            name: name.into(),
            defines: Vec::new(),
            extensions: Vec::new(),
            vertex: vertex.to_vec(),
            fragment: fragment.to_vec(),
            attributes,
        }
    }

    /// Both stages' full sources, composed by [`kiln_gl::compose_source_with_extensions`].
    pub fn compose(&self) -> VariantSource {
        let defines: Vec<(&str, &str)> = self.defines.iter().map(|(k, v)| (k.as_str(), v.as_str())).collect();
        let stage = |stage, extensions: &[&str], chunks: &[Chunk]| {
            let sources: Vec<&str> = chunks.iter().map(|c| c.source).collect();
            compose_source_with_extensions(stage, extensions, &defines, &sources)
        };
        VariantSource {
            name: self.name.clone(),
            vertex: stage(ShaderStage::Vertex, &[], &self.vertex),
            fragment: stage(ShaderStage::Fragment, &self.extensions, &self.fragment),
            attributes: self.attributes,
        }
    }
}

/// Every variant of every pass (the glslangValidator test compiles each of them).
pub fn all_variants() -> Vec<VariantSource> {
    let mut v: Vec<VariantSource> = surface::SurfaceVariant::all().into_iter().map(|v| v.source()).collect();
    v.extend(shadow_volume::recipes().iter().map(ProgramRecipe::compose));
    v.extend(fullscreen::recipes().iter().map(ProgramRecipe::compose));
    v.extend(probes::recipes().iter().map(ProgramRecipe::compose));
    v
}

/// Adds `w` to `warnings` unless it is there already (a warning per material, not per draw).
pub(crate) fn warn_once(warnings: &mut Vec<String>, w: String) {
    if !warnings.contains(&w) {
        warnings.push(w);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chunk_names_are_unique_and_recipes_compose_what_programs_build() {
        let mut recipes: Vec<ProgramRecipe> = surface::SurfaceVariant::all().iter().map(|v| v.recipe()).collect();
        recipes.extend(shadow_volume::recipes());
        recipes.extend(fullscreen::recipes());
        recipes.extend(probes::recipes());
        // A client stores each chunk once, by name: one name, one text.
        let mut by_name = std::collections::HashMap::new();
        for chunk in recipes.iter().flat_map(|r| r.vertex.iter().chain(&r.fragment)) {
            assert_eq!(*by_name.entry(chunk.name).or_insert(chunk.source), chunk.source, "two sources named {}", chunk.name);
        }
        assert_eq!(by_name.len(), 24, "{:?}", by_name.keys());
        let v = surface::SurfaceVariant::all()[0];
        let composed = v.recipe().compose();
        assert_eq!(composed.vertex, v.source().vertex);
        assert!(composed.fragment.contains(&format!("#define VIEW {}\n", v.defines()[9].1)));
    }
}
