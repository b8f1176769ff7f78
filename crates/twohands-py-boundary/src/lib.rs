//! `#[boundary]`: put on a `#[pymethods]` impl block or a `#[pyfunction]`, it runs the body of
//! every function there through `crate::errors::boundary`, which turns a Rust panic into a
//! `RuntimeError` (pyo3 alone would raise its `PanicException`, a `BaseException` that
//! `except Exception` does not catch). Functions that return a plain `T` are made to return
//! `PyResult<T>`, which pyo3 accepts in every position (methods, getters, setters, `#[new]`).
//!
//! It must come before pyo3's attribute, so that pyo3 sees the wrapped functions:
//! `#[boundary] #[pymethods] impl ... {}`.

use proc_macro::TokenStream;
use quote::quote;
use syn::{parse_macro_input, parse_quote, Block, ImplItem, Item, ReturnType, Signature, Type};

#[proc_macro_attribute]
pub fn boundary(attribute: TokenStream, item: TokenStream) -> TokenStream {
    if !attribute.is_empty() {
        let message = "#[boundary] takes no arguments";
        return syn::Error::new(proc_macro2::Span::call_site(), message).to_compile_error().into();
    }
    let mut item = parse_macro_input!(item as Item);
    match &mut item {
        Item::Impl(block) => {
            for member in &mut block.items {
                if let ImplItem::Fn(function) = member {
                    wrap(&mut function.sig, &mut function.block);
                }
            }
        }
        Item::Fn(function) => wrap(&mut function.sig, &mut function.block),
        _ => {
            let message = "#[boundary] goes on a #[pymethods] impl block or a #[pyfunction]";
            return syn::Error::new(proc_macro2::Span::call_site(), message).to_compile_error().into();
        }
    }
    quote!(#item).into()
}

/// Whether `ty` is spelled `PyResult<...>` (the bindings' only spelling of a fallible return).
fn is_py_result(ty: &Type) -> bool {
    matches!(ty, Type::Path(path) if path.path.segments.last().is_some_and(|s| s.ident == "PyResult"))
}

fn wrap(signature: &mut Signature, block: &mut Block) {
    let body = block.clone();
    let returned: Type = match &signature.output {
        ReturnType::Default => parse_quote!(()),
        ReturnType::Type(_, ty) => (**ty).clone(),
    };
    *block = if is_py_result(&returned) {
        parse_quote!({ crate::errors::boundary(|| -> #returned #body) })
    } else {
        signature.output = parse_quote!(-> ::pyo3::PyResult<#returned>);
        // The body as its own closure, so that a `return` in it still returns a `T`.
        parse_quote!({ crate::errors::boundary(|| ::std::result::Result::Ok((|| -> #returned #body)())) })
    };
}
