//! The tuning window: the Rerun viewer embedded in one native window, with our side panel.
//!
//! Wrapped as in Rerun's `extend_viewer_ui` example: a [`re_viewer::App`] fed by a log channel
//! that a [`rerun::RecordingStream`] writes the first analysis into, and our [`panel`] to its
//! right. After an edit only the changed series go to the viewer, as `DropEntity` then
//! `AppendToStore` commands in one batch, so the viewer never shows old and new points mixed on
//! one series and holds the new data by the next frame.
//!
//! With `tune --live` the one run grows from a monitor on a thread of its own ([`live`]): each
//! frame the tuner takes the newest snapshot of the analysis, if any, and sends it whole.

pub mod actions;
pub mod history;
#[cfg(feature = "live")]
pub mod live;
pub mod panel;
pub mod tuner;

use std::collections::HashSet;
use std::time::Duration;

use anyhow::Context as _;
use rerun::external::re_log_channel::{DataSourceMessage, LogSender, LogSource, log_channel};
use rerun::external::re_log_types::{LogMsg, StoreId, TimeReal};
use rerun::external::re_viewer::{self, SystemCommand, SystemCommandSender as _};
use rerun::external::re_viewer_context::TimeControlCommand;
use rerun::external::{eframe, egui};
use rerun::log::Chunk;

use tuner::{Tuner, ViewerSink};

/// A [`rerun::sink::LogSink`] that hands every message to the embedded viewer's channel.
struct ChannelSink(LogSender);

impl rerun::sink::LogSink for ChannelSink {
    fn send(&self, msg: LogMsg) {
        // The viewer closing drops the receiver; nothing is left to show it to.
        let _ = self.0.send(DataSourceMessage::LogMsg(msg));
    }

    fn flush_blocking(&self, _timeout: Duration) -> Result<(), rerun::sink::SinkFlushError> {
        Ok(())
    }
}

/// The embedded viewer as a [`ViewerSink`]: edits go in as store commands.
///
/// Rerun 0.36's `AppendToStore` adds chunks without telling the viewer's per-store caches, so
/// an entity whose series first reaches the store that way is never given a visualizer and
/// stays blank (a live series whose first values come after the window opened, a "previous"
/// series). So the first temporal data of an entity goes through the log stream, which the
/// viewer ingests with its events, and only later replacements as `DropEntity` then
/// `AppendToStore`.
///
/// The order holds because each frame the viewer ingests its log messages first and runs its
/// commands after, at the end of its `logic` and of its `ui`: everything the window sends goes
/// after the viewer's `logic` (the tuner's poll) or before its `ui` (the panel's actions), so
/// a frame's commands (a drop of the roots on a change of run) run before the log messages sent
/// with them, which `replace` flushes into the channel at once rather than leave to the
/// batcher's timer. A command can overtake first data only if the log backlog outlasts a
/// frame's ingest budget (10 ms) until that entity's next change; first data is small.
pub struct EmbeddedViewer {
    commands: re_viewer::CommandSender,
    store_id: StoreId,
    egui: egui::Context,
    stream: rerun::RecordingStream,
    announced: HashSet<String>,
    /// Where the layout went, to frame the experiment's plots again; and the channel its
    /// messages take, straight into the viewer's blueprint store.
    layout: crate::viz::blueprint::Sent,
    channel: LogSender,
}

impl ViewerSink for EmbeddedViewer {
    fn replace(&mut self, chunks: Vec<(String, Chunk)>) {
        let first: HashSet<String> = chunks
            .iter()
            .filter(|(path, c)| !c.is_static() && !c.is_empty() && !self.announced.contains(path))
            .map(|(path, _)| path.clone())
            .collect();
        let (new, known): (Vec<_>, Vec<_>) = chunks.into_iter().partition(|(path, _)| first.contains(path));
        self.announced.extend(first);
        for (path, _) in &known {
            self.commands.send_system(SystemCommand::DropEntity(self.store_id.clone(), path.as_str().into()));
        }
        let known = known.into_iter().map(|(_, c)| c).collect();
        self.commands.send_system(SystemCommand::AppendToStore(self.store_id.clone(), known));
        // Nothing of these entities' series is in the store yet: nothing to drop first.
        self.stream.send_chunks(new.into_iter().map(|(_, c)| c));
        // Into the channel now, so that no later command overtakes them. The channel does not
        // refuse: a flush that fails or waits leaves the chunks to the batcher, later.
        let _ = self.stream.flush_with_timeout(Duration::from_millis(200));
        self.egui.request_repaint();
    }

    fn drop_entities(&mut self, paths: &[String]) {
        for path in paths {
            self.commands.send_system(SystemCommand::DropEntity(self.store_id.clone(), path.as_str().into()));
        }
        self.egui.request_repaint();
    }

    fn reframe(&mut self, frames: &crate::viz::frames::Frames) {
        // A frame that cannot be built leaves the plots as they are: the data is all there.
        if let Ok(messages) = crate::viz::blueprint::reframe_messages(&self.layout, frames) {
            for m in messages {
                let _ = self.channel.send(DataSourceMessage::LogMsg(m));
            }
        }
        self.egui.request_repaint();
    }

    fn seek(&mut self, timeline: &'static str, time_ns: i64) {
        self.commands.send_system(SystemCommand::TimeControlCommands {
            store_id: self.store_id.clone(),
            time_commands: vec![
                TimeControlCommand::SetActiveTimeline(timeline.into()),
                TimeControlCommand::Pause,
                TimeControlCommand::SetTime(TimeReal::from(time_ns)),
            ],
        });
        self.egui.request_repaint();
    }
}

/// The window: the viewer and the tuning panel.
struct TuneApp {
    viewer_app: re_viewer::App,
    viewer: EmbeddedViewer,
    tuner: Tuner,
    panel: panel::PanelState,
}

impl TuneApp {
    fn act(&mut self, actions: Vec<panel::Action>) {
        for action in actions {
            if let Err(e) = self.tuner.act(action, &mut self.viewer) {
                self.tuner.status = format!("{e:#}");
            }
        }
    }
}

impl eframe::App for TuneApp {
    fn clear_color(&self, visuals: &egui::Visuals) -> [f32; 4] {
        // Opaque: without a compositor (Xvfb) a transparent window shows only black.
        if visuals.dark_mode { [0.0, 0.0, 0.0, 1.0] } else { [1.0, 1.0, 1.0, 1.0] }
    }

    fn save(&mut self, storage: &mut dyn eframe::Storage) {
        self.viewer_app.save(storage);
    }

    fn logic(&mut self, ctx: &egui::Context, frame: &mut eframe::Frame) {
        // The viewer first: what the poll sends then reaches it in the order sent (see
        // `EmbeddedViewer`).
        // Undo and redo before the viewer, which would take Ctrl+Z for its own layout's undo.
        let keys = panel::shortcuts(ctx);
        self.viewer_app.logic(ctx, frame);
        self.act(keys);
        if let Err(e) = self.tuner.poll(&mut self.viewer) {
            self.tuner.status = e.to_string();
        }
        if self.tuner.resampling().is_some() {
            ctx.request_repaint_after(Duration::from_millis(100));
        }
        #[cfg(feature = "live")]
        if let Some(feed) = self.tuner.live_feed() {
            // Ctrl-C in the terminal stops the monitor: the window goes with it.
            if feed.stopper().requested() {
                ctx.send_viewport_cmd(egui::ViewportCommand::Close);
            }
            ctx.request_repaint_after(live::SNAPSHOT_EVERY / 2);
        }
    }

    fn ui(&mut self, ui: &mut egui::Ui, frame: &mut eframe::Frame) {
        let mut actions = Vec::new();
        egui::Panel::right("robot_vitals_tuning").default_size(380.0).show(ui, |ui| {
            actions = panel::show(ui, &mut self.tuner, &mut self.panel);
        });
        self.act(actions);
        self.viewer_app.ui(ui, frame);
    }
}

/// Opens the tuning window on a loaded session; returns when the window closes.
pub fn run(mut tuner: Tuner) -> anyhow::Result<()> {
    let runtime = rerun::external::tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .context("starting the viewer's async runtime")?;
    let _runtime = runtime.enter();

    let (tx, rx) = log_channel(LogSource::Sdk);
    let rec = rerun::RecordingStreamBuilder::new(crate::viz::blueprint::APP_ID)
        .recording_name(crate::viz::recording_name(&tuner.info, tuner.analysis()))
        .buffered()?;
    rec.set_sink(Box::new(ChannelSink(tx.clone())));
    let layout = tuner.layout().send(&rec)?;
    let first = tuner.full_update()?;
    let mut announced = HashSet::new();
    for (path, chunk) in &first {
        if !chunk.is_static() && !chunk.is_empty() {
            announced.insert(path.clone());
        }
    }
    rec.send_chunks(first.into_iter().map(|(_, c)| c));
    let store_id =
        rec.store_info().map(|i| i.store_id.clone()).context("the recording stream has no store")?;

    let stream_for_viewer = rec.clone();
    let main_thread = re_viewer::MainThreadToken::i_promise_i_am_on_the_main_thread();
    let mut options = re_viewer::native::eframe_options(None);
    options.viewport = options
        .viewport
        .with_app_id("robot_vitals")
        .with_title(format!("robot-vitals tune · {}", tuner.info.name()))
        .with_transparent(false)
        .with_decorations(true);
    let (commands, command_rx) = re_viewer::command_channel();
    eframe::run_native(
        "robot-vitals tune",
        options,
        Box::new(move |cc| {
            re_viewer::customize_eframe_and_setup_renderer(cc)?;
            let startup = re_viewer::StartupOptions { persist_state: false, ..Default::default() };
            let mut viewer_app = re_viewer::App::with_commands(
                main_thread,
                re_viewer::build_info(),
                re_viewer::AppEnvironment::Custom("robot-vitals".to_owned()),
                startup,
                cc,
                None,
                re_viewer::AsyncRuntimeHandle::from_current_tokio_runtime_or_wasmbindgen()?,
                re_viewer::register_text_log_receiver(),
                (commands.clone(), command_rx),
            );
            viewer_app.add_log_receiver(rx);
            let viewer = EmbeddedViewer {
                commands,
                store_id,
                egui: cc.egui_ctx.clone(),
                stream: stream_for_viewer,
                announced,
                layout,
                channel: tx,
            };
            Ok(Box::new(TuneApp { viewer_app, viewer, tuner, panel: Default::default() }))
        }),
    )
    .map_err(|e| anyhow::anyhow!("the window failed: {e}"))?;
    drop(rec);
    Ok(())
}
