//! PRISM/Storm property syntax (`Pmax=? [ φ ]`), translated to LTL over the
//! model's labels.
