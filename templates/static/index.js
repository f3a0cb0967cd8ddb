/* step2vrml gallery index: find an entry by Greek word, English gloss, handshape or title,
   and filter by category. No server: the index page carries its own search index
   (#search-index, one {id, category, search} per entry, `search` already folded by
   step2vrml.gallery.i18n.search_key). The query is folded the same way here: NFD, the
   combining accents U+0300-U+036F stripped, lower case, final sigma as sigma; every
   word of the query must occur in the entry's text. */
(function () {
  "use strict";
  var data = document.getElementById("search-index");
  var input = document.getElementById("search"), select = document.getElementById("category");
  if (!data || !input || !select) return;
  var index = JSON.parse(data.textContent);
  var found = document.getElementById("found"), none = document.getElementById("no-results");
  function fold(text) {
    return text.normalize("NFD").replace(/[\u0300-\u036f]/g, "").toLowerCase().replace(/ς/g, "σ");
  }
  function apply() {
    var words = fold(input.value).split(/\s+/).filter(Boolean), category = select.value, shown = 0;
    var visible = {};
    index.forEach(function (e) {
      var ok = (!category || e.category === category) &&
               words.every(function (w) { return e.search.indexOf(w) >= 0; });
      var card = document.querySelector('.card[data-entry="' + e.id + '"]');
      if (card) card.hidden = !ok;
      if (ok) { shown += 1; visible[e.category] = true; }
    });
    Array.prototype.forEach.call(document.querySelectorAll("section.category"), function (s) {
      s.hidden = !visible[s.dataset.category];
    });
    found.textContent = (words.length || category) ? found.dataset.template.replace("{n}", shown) : "";
    none.hidden = shown > 0;
    var query = new URLSearchParams();
    if (input.value) query.set("q", input.value);
    if (category) query.set("category", category);
    history.replaceState(null, "", query.toString() ? "?" + query : location.pathname);
  }
  var params = new URLSearchParams(location.search);
  input.value = params.get("q") || "";
  select.value = params.get("category") || "";
  input.addEventListener("input", apply);
  select.addEventListener("change", apply);
  apply();
})();
