//! The files panel: the files opened together, the one shown marked, each a link to open it;
//! one that failed to open is drawn in the error colour and says why on hover.

use eframe::egui;

use crate::app::files::FileList;

/// How many rows the panel shows before it scrolls.
const ROWS: usize = 12;

/// Lists `files`, the one on screen marked; returns the index of a file clicked.
pub fn ui(ui: &mut egui::Ui, files: &FileList) -> Option<usize> {
    ui.label(format!(
        "{} files; the left and right arrow keys step through them",
        files.len()
    ));
    // A row as tall as a selectable label (at least the interact height), and the pitch from
    // one to the next as `show_rows` lays them out.
    let row = ui
        .text_style_height(&egui::TextStyle::Button)
        .max(ui.spacing().interact_size.y);
    let pitch = row + ui.spacing().item_spacing.y;
    let mut open = None;
    // The list scrolls to the file stepped to where it is not wholly in view (the arrow keys
    // step past the rows shown): the current file and the rows wholly in view last frame are
    // kept.
    let (current, id) = (
        files.current_index(),
        egui::Id::unique("meshseg: the files in view"),
    );
    let (last, in_view) = ui
        .data(|d| d.get_temp::<(usize, std::ops::Range<usize>)>(id))
        .unzip();
    let mut area = egui::ScrollArea::vertical()
        .id_salt("files")
        .max_height(pitch * ROWS as f32);
    if last.is_some_and(|l| l != current) && in_view.is_some_and(|r| !r.contains(&current)) {
        let above = current.saturating_sub(ROWS / 2);
        area = area.vertical_scroll_offset(pitch * above as f32);
    }
    // Only the rows in view are laid out: a folder may hold thousands of files.
    let output = area.show_rows(ui, row, files.len(), |ui, rows| {
        for i in rows {
            let Some((path, error)) = files.entry(i) else {
                continue;
            };
            let name = path
                .file_name()
                .map_or(path.display().to_string(), |n| n.to_string_lossy().into());
            let mut text = egui::RichText::new(format!("{}. {name}", i + 1));
            if error.is_some() {
                text = text.color(ui.visuals().error_fg_color);
            }
            let label = ui.selectable_label(files.shown() == Some(i), text);
            let label = match error {
                Some(e) => label.on_hover_text(e),
                None => label.on_hover_text(path.display().to_string()),
            };
            if label.clicked() {
                open = Some(i);
            }
        }
    });
    let top = output.state.clamped_offset().y;
    let first = (top / pitch).ceil().max(0.0) as usize;
    let end = ((top + output.inner_rect.height() - row) / pitch)
        .floor()
        .max(-1.0)
        + 1.0;
    ui.data_mut(|d| d.insert_temp(id, (current, first..end as usize)));
    open
}
