//! TEMPORARY scratch target of the filter engineer; deleted before the report.
#[path = "cpu/filter.rs"]
mod filter;
