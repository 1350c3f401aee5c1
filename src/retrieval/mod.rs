//! Retrieval and the paper's experiments: comparing clips with the core ([`compare`]), the
//! distances behind one enum ([`metric`]: EMD, DTW, Uniform Scaling, Euclidean), databases and
//! k-nearest-neighbour search ([`search`]), precision-recall and classification figures
//! ([`eval`]), and their PNG plots ([`plot`]).

pub mod compare;
pub mod eval;
pub mod metric;
pub mod plot;
pub mod search;
