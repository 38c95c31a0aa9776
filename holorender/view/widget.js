// The notebook widget's view (hr.show; holorender/view/widget.py): the frames of the
// kernel's viewer, driven by the camera and input code of holorender view's page
// (controls.js, bundled in front of this file into the widget's _esm). Everything goes
// over the widget's own comm: requests by model.send, frames back as custom messages
// whose buffer is the PNG.
import {attach, KEYS_HELP} from "./controls.js";

function part(parent, tag, className) {
  const element = document.createElement(tag);
  element.className = className;
  parent.append(element);
  return element;
}

function render({model, el}) {
  const root = part(el, "div", "holorender-view");
  root.tabIndex = 0;  // keys act on the view once it has been clicked
  // JupyterLab's own shortcuts (R, 1-7, arrows in command mode) stay off inside it
  root.dataset.lmSuppressShortcuts = "true";
  root.dataset.pSuppressShortcuts = "true";
  const frame = part(root, "img", "hr-frame");
  frame.alt = "the scene, path-traced";
  frame.draggable = false;
  frame.title = KEYS_HELP.join("\n");
  const bar = part(root, "div", "hr-bar");
  const status = part(bar, "span", "hr-status");
  status.textContent = "waiting for the kernel…";
  const job = part(bar, "span", "hr-job");
  const tools = part(root, "div", "hr-tools");
  const pickers = part(tools, "div", "hr-pickers");
  const views = part(tools, "div", "hr-views");
  const film = part(root, "div", "hr-film");
  film.hidden = true;
  const error = part(root, "div", "hr-error");

  const view = attach({frame, status, pickers, views, film, error, keys: root},
                      (message) => model.send(message));
  function received(message, buffers) {
    if (message.type === "frame") error.textContent = "";
    if (view.receive(message)) {  // (shown by the shared code; a frame's PNG is its buffer)
      if (message.type === "frame" && buffers && buffers.length) view.picture(buffers[0]);
    } else if (message.type === "rendering") {
      job.textContent = ` · still ${message.path}: ${message.spp} / ${message.of} spp`;
    } else if (message.type === "rendered") {
      job.textContent = ` · still ${message.path} in ${message.seconds} s`;
    }
  }
  model.on("msg:custom", received);
  model.send({op: "hello"});  // the kernel answers with the hello and the frame it has
  return () => {
    model.off("msg:custom", received);
    view.detach();
  };
}

export default {render};
