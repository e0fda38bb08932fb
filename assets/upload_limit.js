// dcc.Upload drops a file over its max_size without a word (issue 16): say so in the panel's message.
// The limit is the server's --max-upload-mb, written by the panel on the upload's hint (data-max-bytes);
// "data-message" is SettingsIds.DATA_MESSAGE.
(function () {
  const MEGABYTE = 1024 * 1024;

  function sayTooLarge(event) {
    const zone = event.target.closest && event.target.closest(".upload");
    const hint = zone && zone.querySelector("[data-max-bytes]");
    const files = (event.dataTransfer || event.target).files;
    const message = document.getElementById("data-message");
    if (!hint || !files || !message) return;
    const limit = Number(hint.dataset.maxBytes);
    const big = Array.from(files).find((file) => file.size > limit);
    if (!big) return;
    const size = (big.size / MEGABYTE).toFixed(1);
    const allowed = Number((limit / MEGABYTE).toPrecision(3));
    message.textContent = `${big.name} is ${size} MB; the upload limit is ${allowed} MB ` +
      "(put bigger logs in the server's sample folder).";
    message.className = "message error";
  }

  document.addEventListener("change", sayTooLarge, true);
  document.addEventListener("drop", sayTooLarge, true);
})();
