//! Options shared by several subcommands (model loading, labels).
