//! The error type of arthro-contact.

/// Everything that can go wrong in arthro-contact.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ContactError {
    /// A parameter is out of its valid range (a non-positive modulus or thickness, a Poisson
    /// ratio outside (-1, 0.5), a non-positive search window). The message names the parameter
    /// and the value given; pass a finite value in the stated range.
    #[error("invalid parameter {name}: {reason}")]
    InvalidParameter {
        /// The parameter's name as in the API (for example `poisson_ratio`).
        name: &'static str,
        /// What is wrong with it, including the value given.
        reason: String,
    },
    /// A mesh cannot be used for contact (no triangles, a zero-area triangle in the insert,
    /// per-element data whose length differs from the number of triangles). Repair the mesh or
    /// pass matching per-element data.
    #[error("invalid mesh: {0}")]
    InvalidMesh(String),
    /// A pressure law was asked for a depth it cannot represent: the large-strain law at a depth
    /// equal to or beyond the layer thickness (the layer is fully compressed). Reduce the
    /// interpenetration (the solver overshot) or use a thicker layer.
    #[error(
        "depth {depth} mm reaches the layer thickness {thickness} mm: the layer is fully compressed"
    )]
    Overclosed {
        /// The depth asked for (mm).
        depth: f64,
        /// The layer thickness at the element (mm).
        thickness: f64,
    },
    /// The femur lies deeper in the insert than the search window reaches: along the normal of
    /// `element` the femoral surface is `depth` mm below the element, beyond the window `window`
    /// mm, so the window sees no surface there and would report no contact. Widen the window
    /// (`ContactOptions::window`) past the depth, or start from a shallower pose.
    #[error(
        "overlap deeper than the search window: the femur is {depth} mm inside the insert at element {element} (the deepest of {elements} element(s) beyond the window) but the search window is {window} mm; widen the window or start from a shallower pose"
    )]
    DeepOverlap {
        /// The deepest element affected (insert triangle index).
        element: usize,
        /// Its depth of interpenetration (mm), the largest found.
        depth: f64,
        /// The search window (mm).
        window: f64,
        /// Number of elements affected.
        elements: usize,
    },
    /// A contact cache built for another insert layer was passed (its length differs from the
    /// number of elements). Create the cache with [`crate::ContactCache::new`] for this layer.
    #[error("contact cache holds {cache} elements but the layer has {layer}")]
    CacheMismatch {
        /// Number of elements the cache was built for.
        cache: usize,
        /// Number of elements of the layer.
        layer: usize,
    },
}

impl ContactError {
    /// Shorthand for [`ContactError::InvalidParameter`].
    pub(crate) fn param(name: &'static str, reason: impl Into<String>) -> Self {
        Self::InvalidParameter {
            name,
            reason: reason.into(),
        }
    }
}
