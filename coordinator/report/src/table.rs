//! A folder's CSV (`generations.csv`, `evaluations.csv`, `bodies.csv`, ...) read back by its
//! header into the row types of `runs::rows`, plain or gzip-compressed, with errors that name
//! the file and line: a column renamed or a row cut short by a crash is one clear error.

use anyhow::Context;
use std::path::{Path, PathBuf};

/// A CSV file with a header row.
#[derive(Clone, Debug)]
pub struct Table {
    path: PathBuf,
    header: csv::StringRecord,
    rows: Vec<csv::StringRecord>,
}

impl Table {
    /// Reads and parses `path`.
    pub fn read(path: &Path) -> anyhow::Result<Table> {
        let text = std::fs::read(path).with_context(|| format!("reading {}", path.display()))?;
        Table::parse(&text, path)
    }

    /// Reads `path`, or else its gzip-compressed `path.gz` (how committed runs keep their
    /// per-evaluation files); None if neither is there.
    pub fn read_either(path: &Path) -> anyhow::Result<Option<Table>> {
        if path.is_file() {
            return Table::read(path).map(Some);
        }
        let mut packed = path.as_os_str().to_owned();
        packed.push(".gz");
        let packed = PathBuf::from(packed);
        if !packed.is_file() {
            return Ok(None);
        }
        let file = std::fs::File::open(&packed)
            .with_context(|| format!("reading {}", packed.display()))?;
        let mut text = Vec::new();
        std::io::Read::read_to_end(&mut flate2::read::GzDecoder::new(file), &mut text)
            .with_context(|| format!("decompressing {}", packed.display()))?;
        Table::parse(&text, &packed).map(Some)
    }

    /// Parses `text`, naming `path` in errors. Every row must have the header's number of
    /// fields (a row cut short by a crash is an error, not a silent gap).
    pub fn parse(text: &[u8], path: &Path) -> anyhow::Result<Table> {
        let mut reader = csv::ReaderBuilder::new().from_reader(text);
        let header =
            reader.headers().with_context(|| format!("{}: no header row", path.display()))?.clone();
        let rows = reader
            .records()
            .collect::<Result<Vec<_>, _>>()
            .with_context(|| format!("reading {}", path.display()))?;
        Ok(Table { path: path.to_path_buf(), header, rows })
    }

    /// Every row as `T` (a row type of `runs::rows`), by the header's column names; an error
    /// names the file and line, and the column where one field is at fault.
    pub fn rows<T: serde::de::DeserializeOwned>(&self) -> anyhow::Result<Vec<T>> {
        self.rows.iter().map(|row| runs::rows::record(row, &self.header, &self.path)).collect()
    }

    /// The number of data rows.
    pub fn len(&self) -> usize {
        self.rows.len()
    }

    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table(text: &str) -> anyhow::Result<Table> {
        Table::parse(text.as_bytes(), Path::new("g.csv"))
    }

    /// A small row type for the tests.
    #[derive(Debug, PartialEq, serde::Deserialize)]
    struct Row {
        generation: u32,
        fitness: Option<f64>,
        #[serde(default)]
        reason: String,
    }

    #[test]
    fn columns_by_name_and_quoted_fields() {
        let t = table("generation,fitness,reason\n0,0.5,\n1,,\"fell, then flipped\"\n").unwrap();
        assert_eq!(t.len(), 2);
        let rows: Vec<Row> = t.rows().unwrap();
        assert_eq!(rows[0].fitness, Some(0.5));
        assert_eq!(rows[1].fitness, None);
        assert_eq!(rows[1].reason, "fell, then flipped");
    }

    #[test]
    fn a_compressed_file_is_read_when_the_plain_one_is_not_there() {
        let dir = std::env::temp_dir().join(format!("dirloco-table-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let plain = dir.join("evaluations.csv");
        assert!(Table::read_either(&plain).unwrap().is_none(), "neither file");
        let mut gz = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::default());
        std::io::Write::write_all(&mut gz, b"generation,fitness\n0,0.25\n").unwrap();
        std::fs::write(dir.join("evaluations.csv.gz"), gz.finish().unwrap()).unwrap();
        let t = Table::read_either(&plain).unwrap().unwrap();
        let rows: Vec<Row> = t.rows().unwrap();
        assert_eq!((t.len(), rows[0].fitness), (1, Some(0.25)));
        std::fs::write(&plain, "generation,fitness\n0,0.5\n1,0.75\n").unwrap();
        assert_eq!(Table::read_either(&plain).unwrap().unwrap().len(), 2, "the plain file first");
        std::fs::write(dir.join("evaluations.csv.gz"), b"not gzip").unwrap();
        std::fs::remove_file(&plain).unwrap();
        let e = format!("{:#}", Table::read_either(&plain).unwrap_err());
        assert!(e.contains("decompressing") && e.contains("evaluations.csv.gz"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// Every committed `name` (compressed), read through its row type `T`, whose header is
    /// one of `headers`, and written again by it (`line`): the same bytes where the file has
    /// one of today's headers, and rows that read where it has an older one (a column added
    /// since is missing). Returns the files and rows read.
    fn committed_files_read_and_write_back<T>(
        name: &str,
        headers: &[&str],
        of_this_kind: fn(&str) -> bool,
        line: fn(&T) -> String,
    ) -> (usize, usize)
    where
        T: serde::de::DeserializeOwned + serde::Serialize,
    {
        fn walk(dir: &Path, name: &str, out: &mut Vec<PathBuf>) {
            for entry in std::fs::read_dir(dir).unwrap() {
                let path = entry.unwrap().path();
                if path.is_dir() {
                    walk(&path, name, out);
                } else if path.file_name().is_some_and(|n| n == name) {
                    out.push(path);
                }
            }
        }
        let mut files = Vec::new();
        let results = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/results");
        walk(&results, &format!("{name}.gz"), &mut files);
        walk(&results, name, &mut files);
        let mut rows = 0;
        let mut read = 0;
        for file in &files {
            let mut text = String::new();
            if file.extension().is_some_and(|e| e == "gz") {
                std::io::Read::read_to_string(
                    &mut flate2::read::GzDecoder::new(std::fs::File::open(file).unwrap()),
                    &mut text,
                )
                .unwrap();
            } else {
                text = std::fs::read_to_string(file).unwrap();
            }
            if !text.is_empty() && !of_this_kind(text.lines().next().unwrap_or_default()) {
                continue; // another file of the same name (an evolution's generations.csv)
            }
            read += 1;
            let typed: Vec<T> = Table::parse(text.as_bytes(), file).unwrap().rows().unwrap();
            rows += typed.len();
            // Some committed infancies keep an empty log (0 bytes): no rows.
            let Some(header) = headers.iter().find(|h| text.starts_with(&format!("{h}\n"))) else {
                continue;
            };
            let again: String =
                std::iter::once(format!("{header}\n")).chain(typed.iter().map(line)).collect();
            assert!(again == text, "{} reads and writes back otherwise", file.display());
        }
        (read, rows)
    }

    #[test]
    fn every_committed_dispatch_log_reads_and_writes_back_the_same_through_its_row_type() {
        use runs::rows::DispatchRow;
        let (files, rows) = committed_files_read_and_write_back::<DispatchRow>(
            "dispatch.csv",
            &[DispatchRow::HEADER],
            |_| true,
            |r| runs::rows::line(r).unwrap(),
        );
        assert!(files > 1000 && rows > 10_000, "{files} files, {rows} rows");
    }

    #[test]
    fn every_committed_evaluations_file_reads_and_writes_back_the_same_through_its_row_type() {
        use runs::rows::EvaluationRow;
        let (files, rows) = committed_files_read_and_write_back::<EvaluationRow>(
            "evaluations.csv",
            &[EvaluationRow::HEADER],
            |_| true,
            |r| runs::rows::line(r).unwrap(),
        );
        assert!(files > 1000 && rows > 100_000, "{files} files, {rows} rows");
    }

    #[test]
    fn every_committed_runs_generations_file_reads_and_writes_back_the_same_through_its_row_type() {
        use runs::rows::GenerationRow;
        // A run's, not an evolution's (which has `best_body` in the fourth column).
        let (files, rows) = committed_files_read_and_write_back::<GenerationRow>(
            "generations.csv",
            &[GenerationRow::HEADER],
            |header| header.starts_with("generation,best_fitness,mean_fitness,median_fitness,"),
            |r| runs::rows::line(r).unwrap(),
        );
        assert!(files > 4000 && rows > 20_000, "{files} files, {rows} rows");
    }

    #[test]
    fn every_committed_relearn_table_reads_and_writes_back_the_same_through_its_row_type() {
        use runs::rows::RelearnRow;
        let (files, rows) = committed_files_read_and_write_back::<RelearnRow>(
            "relearn.csv",
            &[RelearnRow::HEADER],
            |_| true,
            |r| runs::rows::line(r).unwrap(),
        );
        assert!(files >= 7 && rows > 300, "{files} files, {rows} rows");
    }

    #[test]
    fn every_committed_bodies_file_reads_and_writes_back_the_same_through_its_row_type() {
        use runs::rows::BodyRow;
        let screened = format!("{}{}", BodyRow::HEADER, BodyRow::RUNGS);
        let (files, rows) = committed_files_read_and_write_back::<BodyRow>(
            "bodies.csv",
            &[BodyRow::HEADER, &screened],
            |_| true,
            |r| runs::rows::line_with(r, r.rungs().as_ref()).unwrap(),
        );
        // Before issue 34 (no `age` ...): read only; issue 34's and issue 43's: byte for byte.
        assert!(files >= 25 && rows > 5_000, "{files} files, {rows} rows");
    }

    #[test]
    fn every_committed_evolutions_generations_file_reads_and_writes_back_the_same_through_its_row_type()
     {
        use runs::rows::EvolutionRow;
        let spent = format!("{}{}", EvolutionRow::HEADER, EvolutionRow::SPENT);
        // An evolution's, not a run's (which has `median_fitness` in the fourth column).
        let (files, rows) = committed_files_read_and_write_back::<EvolutionRow>(
            "generations.csv",
            &[EvolutionRow::HEADER, &spent],
            |header| header.starts_with("generation,best_fitness,mean_fitness,best_body,"),
            |r| runs::rows::line_with(r, r.spent().as_ref()).unwrap(),
        );
        assert!(files >= 15 && rows > 150, "{files} files, {rows} rows");
    }

    #[test]
    fn errors_name_the_file_line_and_column() {
        let t = table("generation,fitness\n0,0.5\n1,abc\n").unwrap();
        let e = format!("{:#}", t.rows::<Row>().unwrap_err());
        assert!(e.contains("g.csv, line 3, column fitness") && e.contains("\"abc\""), "{e}");
        #[derive(Debug, serde::Deserialize)]
        #[allow(dead_code)]
        struct Measured {
            delta_deg: f64,
        }
        let e = format!("{:#}", t.rows::<Measured>().unwrap_err());
        assert!(e.contains("g.csv") && e.contains("missing field `delta_deg`"), "{e}");
        let e = format!("{:#}", table("generation,fitness\n0,0.5\n1\n").unwrap_err());
        assert!(e.contains("g.csv") && e.contains("line: 3"), "a row cut short: {e}");
    }
}
