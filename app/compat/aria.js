// The page's accessibility fences in BokehJS (app/compat/aria.py; bokeh 3.9.2, panel 1.9.6).
// BokehJS gives no slider handle, spin button or tab header an accessible name or role, and a button
// it re-renders (a new label, disabled) loses the keyboard focus; no public option or hook changes
// that, so the views' prototypes are wrapped here, and the views already drawn are done once.
(function () {
  if (window.__ftc_aria) return;
  window.__ftc_aria = true;
  const req = Bokeh.require;
  const Slider = req("models/widgets/sliders/abstract_slider").AbstractSliderView.prototype;
  const Spinner = req("models/widgets/spinner").SpinnerView.prototype;
  const Button = req("models/widgets/abstract_button").AbstractButtonView.prototype;
  const Tabs = req("models/layouts/tabs").TabsView.prototype;

  function name_handles(view) {         // each handle of a slider is named by the slider's title
    if (view.slider_el == null) return;
    for (const h of view.slider_el.querySelectorAll(".noUi-handle")) {
      h.setAttribute("aria-label", view.model.title || "value");
    }
  }
  function name_spin(view) {            // the arrows of a number box: named, out of the tab order
    const title = view.model.title || "the value";
    for (const [el, verb] of [[view.btn_up_el, "Increase"], [view.btn_down_el, "Decrease"]]) {
      if (el == null) continue;
      el.setAttribute("aria-label", `${verb} ${title}`);
      el.tabIndex = -1;
    }
  }
  function tab_roles(view) {            // the ARIA tabs pattern on Bokeh's tab headers
    const headers = view.header_els || [];
    if (view.headers_wrapper_el == null) return;
    view.headers_wrapper_el.setAttribute("role", "tablist");
    const active = view.model.active;
    headers.forEach((el, i) => {
      el.setAttribute("role", "tab");
      el.id = `ftc-tab-${view.model.id}-${i}`;
      el.setAttribute("aria-selected", String(i == active));
      if (!el.matches(":focus")) el.tabIndex = i == active ? 0 : -1;
      const panel = view.child_views[i];
      if (panel != null && panel.el != null) {
        panel.el.setAttribute("role", "tabpanel");
        panel.el.setAttribute("aria-labelledby", el.id);
      }
    });
  }
  function tab_keys(view) {             // arrows, Home, End move between tabs; Enter, Space open one
    (view.header_els || []).forEach((el, i) => {
      el.addEventListener("keydown", (event) => {
        const n = view.header_els.length;
        const to = {ArrowRight: (i + 1) % n, ArrowLeft: (i + n - 1) % n, Home: 0, End: n - 1}[event.key];
        if (to !== undefined) {
          event.preventDefault();
          view.header_els.forEach((h, k) => { h.tabIndex = k == to ? 0 : -1; });
          view.header_els[to].focus();
        } else if (event.key == "Enter" || event.key == " ") {
          event.preventDefault();
          view.change_active(i);
        }
      });
    });
  }

  const slider_render = Slider.render;
  Slider.render = function () { slider_render.call(this); name_handles(this); };
  const spin_input = Spinner._render_input;
  Spinner._render_input = function () { const el = spin_input.call(this); name_spin(this); return el; };
  const update_headers = Tabs._update_headers;
  Tabs._update_headers = function () {  // new headers (a tab's view built): the focused one stays focused
    const root = this.shadow_el;
    const had = (this.header_els || []).findIndex((el) => root != null && root.activeElement === el);
    update_headers.call(this);
    tab_keys(this);
    tab_roles(this);
    if (had >= 0 && this.header_els[had] != null) this.header_els[had].focus();
  };
  const update_active = Tabs.update_active;
  Tabs.update_active = function () { update_active.call(this); tab_roles(this); };
  const button_render = Button.render;
  Button.render = function () {         // a re-rendered button keeps the focus it had
    const root = this.shadow_el;
    const had = this.button_el != null && root != null && root.activeElement === this.button_el;
    button_render.call(this);
    if (!had) return;
    if (this.model.disabled) {          // a disabled button cannot hold it: its group does, in its place
      this.group_el.tabIndex = -1;
      this.group_el.focus();
    } else {
      this.button_el.focus();
    }
  };

  for (const view of Bokeh.index.all_views()) {      // the views drawn before this ran
    if (view instanceof Slider.constructor) name_handles(view);
    else if (view instanceof Spinner.constructor) name_spin(view);
    else if (view instanceof Tabs.constructor) { tab_keys(view); tab_roles(view); }
  }
  // the template's sidebar list holds divs, not list items: it is a layout, not a list
  for (const ul of document.querySelectorAll("ul.nav")) ul.setAttribute("role", "presentation");
})();
