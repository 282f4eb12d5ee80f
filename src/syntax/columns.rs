//! Codyn's whitespace-separated matrix columns, rewritten to commas before an expression is
//! parsed: `[1 2; 3 4]` is `[1, 2; 3, 4]`.
//!
//! Owns the unary-minus rule: inside a matrix literal, whitespace between two operands
//! separates columns, and so does whitespace before a `-`, `+` or `!` that is directly
//! followed by its operand (`[1 -2]` is two elements, `[1 - 2]` and `[1 -  2]` one). A name
//! followed by whitespace and `(` stays a call (`[sin (x) 2]` is two elements). Brackets
//! after an operand are indices (`m[1 2]` is not a matrix), parentheses switch the rule off.
//! The rewrite replaces one whitespace byte by `,`, so byte offsets (spans) do not move.

use std::borrow::Cow;

fn ends_operand(c: char) -> bool {
    c.is_alphanumeric() || matches!(c, '_' | ')' | ']' | '\'' | 'ᵀ' | '²' | '.' | 'π' | '∞')
}

fn starts_operand(c: char) -> bool {
    c.is_alphanumeric() || matches!(c, '_' | '(' | '[' | '.' | '√' | 'π' | '∞' | '∑' | '∏')
}

/// The text with the column separators of matrix literals made explicit.
pub fn matrix_commas(text: &str) -> Cow<'_, str> {
    if !text.contains('[') {
        return Cow::Borrowed(text);
    }
    let chars: Vec<(usize, char)> = text.char_indices().collect();
    // true: a matrix literal; false: an index or a parenthesis.
    let mut stack: Vec<bool> = Vec::new();
    let mut commas = Vec::new();
    let mut prev: Option<usize> = None; // index in `chars` of the last non-space char
    let mut i = 0;
    while i < chars.len() {
        let c = chars[i].1;
        if c.is_whitespace() {
            let start = i;
            while i < chars.len() && chars[i].1.is_whitespace() {
                i += 1;
            }
            if stack.last() == Some(&true) && i < chars.len() {
                if let Some(p) = prev {
                    if separates(&chars, p, i) {
                        commas.push(chars[start].0);
                    }
                }
            }
            continue;
        }
        match c {
            '[' => stack.push(prev.is_none_or(|p| !ends_operand(chars[p].1))),
            '(' => stack.push(false),
            ']' | ')' => {
                stack.pop();
            }
            _ => {}
        }
        prev = Some(i);
        i += 1;
    }
    if commas.is_empty() {
        return Cow::Borrowed(text);
    }
    let mut out = text.to_string();
    for at in commas {
        out.replace_range(at..at + 1, ",");
    }
    Cow::Owned(out)
}

/// Whether the whitespace between `chars[a]` and `chars[b]` separates two elements.
fn separates(chars: &[(usize, char)], a: usize, b: usize) -> bool {
    let (pa, nb) = (chars[a].1, chars[b].1);
    if !ends_operand(pa) {
        return false;
    }
    if matches!(nb, '-' | '+' | '!') {
        return chars.get(b + 1).is_some_and(|&(_, c)| starts_operand(c));
    }
    if !starts_operand(nb) || (nb == '.' && !chars.get(b + 1).is_some_and(|&(_, c)| c.is_ascii_digit())) {
        return false;
    }
    if nb == '(' {
        // `name (x)` is a call; a number or a closing bracket before `(` is not.
        let mut k = a;
        while k > 0 && (chars[k - 1].1.is_alphanumeric() || chars[k - 1].1 == '_') {
            k -= 1;
        }
        let first = chars[k].1;
        if first.is_alphabetic() || first == '_' {
            return false;
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::matrix_commas;

    #[test]
    fn columns() {
        assert_eq!(matrix_commas("[1 2; 3 4]"), "[1,2; 3,4]");
        assert_eq!(matrix_commas("[1 -2]"), "[1,-2]");
        assert_eq!(matrix_commas("[1 - 2]"), "[1 - 2]");
        assert_eq!(matrix_commas("[1, 2 3]"), "[1, 2,3]");
        assert_eq!(matrix_commas("m[1 + 1]"), "m[1 + 1]");
        assert_eq!(matrix_commas("[sin (x) 2]"), "[sin (x),2]");
        assert_eq!(matrix_commas("[(1 -2) 3]"), "[(1 -2),3]");
        assert_eq!(matrix_commas("[a .* b]"), "[a .* b]");
        assert_eq!(matrix_commas("[a .5]"), "[a,.5]");
    }
}
