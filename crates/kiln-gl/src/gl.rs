//! The context handle every resource holds.

/// The shared GL function table.
pub type Gl = std::rc::Rc<glow::Context>;
