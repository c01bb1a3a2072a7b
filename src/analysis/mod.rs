//! After tuning: best configuration, validation runs, the book's statistics (issue 5).
