//! The rows of a CSV text, split by `csv-core` (quoted fields, CRLF), with the line each starts
//! on and a cap on its fields that is a constant of the reader, never a number from the file, so
//! that a row of a million commas costs nothing.

/// A row with more fields than the reader takes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TooManyFields {
    /// The row's 1-based line.
    pub line: usize,
    /// The most fields a row may have.
    pub max: usize,
}

/// The rows of a CSV text; blank lines are skipped, and fields are trimmed of spaces.
pub struct CsvRows<'a> {
    input: &'a [u8],
    reader: csv_core::Reader,
    /// The line the unread input starts on.
    line: usize,
    output: Vec<u8>,
    ends: Vec<usize>,
}

/// One row: its line and its fields.
pub struct Row<'r> {
    /// The 1-based line it starts on.
    pub line: usize,
    output: &'r [u8],
    ends: &'r [usize],
}

impl<'r> Row<'r> {
    /// The number of fields.
    pub fn len(&self) -> usize {
        self.ends.len()
    }

    /// Whether the row has no field (never, for a row [`CsvRows`] gives).
    pub fn is_empty(&self) -> bool {
        self.ends.is_empty()
    }

    /// Field `i`, trimmed; empty past the last.
    pub fn field(&self, i: usize) -> &'r str {
        let Some(&end) = self.ends.get(i) else { return "" };
        let start = if i == 0 { 0 } else { self.ends[i - 1] };
        // The fields are cut from a `str` at ASCII delimiters, so they are UTF-8.
        std::str::from_utf8(&self.output[start..end]).unwrap_or_default().trim()
    }

    /// Every field, trimmed.
    pub fn fields(&self) -> impl Iterator<Item = &'r str> + '_ {
        (0..self.len()).map(|i| self.field(i))
    }
}

impl<'a> CsvRows<'a> {
    /// The rows of `text`, each of at most `max_fields` fields.
    pub fn new(text: &'a str, max_fields: usize) -> CsvRows<'a> {
        CsvRows {
            input: text.as_bytes(),
            reader: csv_core::Reader::new(),
            line: 1,
            output: vec![0; 256],
            ends: vec![0; max_fields.max(1)],
        }
    }

    /// The next row that is not blank, `None` at the end of the text.
    #[allow(clippy::should_implement_trait)] // a row borrows the reader's buffers: not an Iterator
    pub fn next(&mut self) -> Option<Result<Row<'_>, TooManyFields>> {
        loop {
            let blank = self.input.iter().take_while(|b| matches!(b, b'\n' | b'\r')).copied();
            let start_line = self.line + blank.filter(|b| *b == b'\n').count();
            let (mut out, mut fields) = (0, 0);
            loop {
                let (result, nin, nout, nend) =
                    self.reader.read_record(self.input, &mut self.output[out..], &mut self.ends[fields..]);
                self.consume(nin);
                // The ends count from the row's start, across calls.
                out += nout;
                fields += nend;
                match result {
                    csv_core::ReadRecordResult::InputEmpty => continue,
                    csv_core::ReadRecordResult::OutputFull => {
                        let grown = self.output.len() * 2;
                        self.output.resize(grown, 0);
                    }
                    csv_core::ReadRecordResult::OutputEndsFull => {
                        let max = self.ends.len();
                        self.skip_rest_of_record();
                        return Some(Err(TooManyFields { line: start_line, max }));
                    }
                    csv_core::ReadRecordResult::Record => break,
                    csv_core::ReadRecordResult::End => return None,
                }
            }
            let blank = fields == 1 && std::str::from_utf8(&self.output[..out]).is_ok_and(|f| f.trim().is_empty());
            if !blank {
                return Some(Ok(Row { line: start_line, output: &self.output[..out], ends: &self.ends[..fields] }));
            }
        }
    }

    /// Moves past `n` bytes of the input, counting the lines they end.
    fn consume(&mut self, n: usize) {
        self.line += self.input[..n].iter().filter(|b| **b == b'\n').count();
        self.input = &self.input[n..];
    }

    /// Reads past the rest of a record refused for its width, so that the reader stays in step.
    fn skip_rest_of_record(&mut self) {
        loop {
            let (result, nin, _, _) = self.reader.read_record(self.input, &mut self.output, &mut self.ends);
            self.consume(nin);
            if matches!(result, csv_core::ReadRecordResult::Record | csv_core::ReadRecordResult::End) {
                return;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rows(text: &str, max: usize) -> Vec<Result<(usize, Vec<String>), TooManyFields>> {
        let mut rows = CsvRows::new(text, max);
        let mut out = Vec::new();
        while let Some(row) = rows.next() {
            out.push(row.map(|r| (r.line, r.fields().map(str::to_string).collect())));
        }
        out
    }

    fn ok(line: usize, fields: &[&str]) -> Result<(usize, Vec<String>), TooManyFields> {
        Ok((line, fields.iter().map(|f| f.to_string()).collect()))
    }

    #[test]
    fn rows_keep_their_lines_across_blank_lines_quotes_and_crlf() {
        let text = "a, b\n\n  \n1,\"2,3\"\r\n\"x\ny\",4\n5";
        assert_eq!(rows(text, 8), [ok(1, &["a", "b"]), ok(4, &["1", "2,3"]), ok(5, &["x\ny", "4"]), ok(7, &["5"])]);
        assert_eq!(rows("", 8), []);
        assert_eq!(rows("\n\n", 8), []);
    }

    #[test]
    fn a_row_wider_than_the_cap_is_refused_and_the_next_one_read() {
        let wide = vec!["1"; 100_000].join(",");
        let text = format!("1,2\n{wide}\n3,4\n");
        assert_eq!(rows(&text, 4), [ok(1, &["1", "2"]), Err(TooManyFields { line: 2, max: 4 }), ok(3, &["3", "4"])]);
    }

    #[test]
    fn a_long_field_grows_the_buffer() {
        let long = "9".repeat(10_000);
        assert_eq!(rows(&format!("{long},1"), 2), [ok(1, &[&long, "1"])]);
    }
}
