//! The real app rendered headlessly (egui_kittest + wgpu, e.g. lavapipe):
//! the snapshot tests' harness and `fingercal render`.

use super::FingercalApp;

/// How far to calibrate before a screenshot.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Steps {
    Iterations(usize),
    Converged,
}

/// A headless harness of the real app (egui_kittest + wgpu, e.g. lavapipe).
pub fn harness(size: (u32, u32), dark: bool) -> crate::Result<egui_kittest::Harness<'static, FingercalApp>> {
    check_adapter()?;
    let harness = egui_kittest::Harness::builder()
        .with_size([size.0 as f32, size.1 as f32])
        .with_pixels_per_point(1.0)
        .with_theme(if dark { egui::Theme::Dark } else { egui::Theme::Light })
        .with_render_cursor(false)
        .with_accessibility_check(false)
        .with_max_steps(8)
        .wgpu()
        .build_eframe(|cc| {
            let mut app = FingercalApp::new(cc);
            app.dark = dark;
            cc.egui_ctx.set_theme(if dark { egui::Theme::Dark } else { egui::Theme::Light });
            app
        });
    Ok(harness)
}

/// Fails with an install hint when no wgpu adapter exists (instead of kittest's panic).
pub fn check_adapter() -> crate::Result<()> {
    let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
    let adapters = pollster::block_on(instance.enumerate_adapters(wgpu::Backends::all()));
    if adapters.is_empty() {
        return Err(crate::Error::new(
            "no wgpu adapter found: install Mesa's software Vulkan driver (apt-get install -y mesa-vulkan-drivers)",
        ));
    }
    Ok(())
}

/// Renders the whole app for a trial file's bytes headlessly (`fingercal render`).
pub fn render_screenshot(
    trial_bytes: &[u8],
    trial_name: &str,
    size: (u32, u32),
    steps: Steps,
    dark: bool,
) -> crate::Result<image::RgbaImage> {
    render_app(size, dark, |app| {
        app.load_trial(trial_bytes, trial_name).map_err(crate::Error::new)?;
        take_steps(app, steps);
        Ok(())
    })
}

/// Stops when the solver stops, however large n is.
fn take_steps(app: &mut FingercalApp, steps: Steps) {
    match steps {
        Steps::Iterations(n) => {
            app.state.cal.run(n);
        }
        Steps::Converged => app.state.run_to_end(),
    }
}

/// Renders the app in a link's state (`fingercal render --state`), the
/// explorer held at the peak of its swing. A bad value is an error here: a
/// script must not get a figure of some other state.
pub fn render_state_screenshot(
    trial: Option<(&[u8], &str)>,
    url_state: &str,
    size: (u32, u32),
    steps: Option<Steps>,
    dark: bool,
) -> crate::Result<image::RgbaImage> {
    render_app(size, dark, |app| {
        if let Some((bytes, name)) = trial {
            app.load_trial(bytes, name).map_err(crate::Error::new)?;
        }
        let bad = app.teaching.apply_url_state(&mut app.state, url_state);
        if !bad.is_empty() {
            return Err(crate::Error::new(format!("--state: {}", bad.join("; "))));
        }
        if let Some(steps) = steps {
            take_steps(app, steps);
        }
        app.state.explorer.paused = true;
        app.state.explorer.phase = std::f64::consts::FRAC_PI_2;
        Ok(())
    })
}

fn render_app(
    size: (u32, u32),
    dark: bool,
    prepare: impl FnOnce(&mut FingercalApp) -> crate::Result<()>,
) -> crate::Result<image::RgbaImage> {
    let mut h = harness(size, dark)?;
    prepare(h.state_mut())?;
    h.run_steps(3);
    h.render().map_err(|e| crate::Error::new(format!("rendering failed: {e}")))
}
