//! Fuzzes the expression parser and what follows a successful parse: printing, re-parsing,
//! differentiation and expansion must never panic (nor run past libFuzzer's -timeout), and
//! printing must round-trip.
#![no_main]

use libfuzzer_sys::fuzz_target;
use ridegen::expr::{Atom, SymbolKind, SymbolTable, Text, parse, partial, print};

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let mut table = SymbolTable::new();
    for name in ["k", "m", "c"] {
        table.declare(name, SymbolKind::Parameter).unwrap();
    }
    let x = table.declare("x", SymbolKind::Coordinate).unwrap();
    table.declare("y", SymbolKind::Coordinate).unwrap();
    table.declare("u", SymbolKind::Control).unwrap();
    let Ok(e) = parse(text, &table) else { return };
    let printed = print(&e, &table, &Text);
    // Printing round-trips. Exact expressions come back identical; a float (only after an
    // overflow of exact arithmetic, e.g. 5555^-57 - 4) may come back as the rational it prints
    // as, after which the text is stable.
    let again = parse(&printed, &table).expect("printed expressions parse");
    let reprinted = print(&again, &table, &Text);
    let third = parse(&reprinted, &table).expect("reprinted expressions parse");
    assert_eq!(print(&third, &table, &Text), reprinted, "round trip of {printed}");
    if e.size() < 2_000 {
        let _ = partial(&e, Atom::of(x), &table);
        let _ = partial(&e, Atom::of(x).differentiated(), &table);
    }
    // Expansion runs within the engine's budgets on any input: it ends, or says it would not.
    let _ = e.expand();
});
