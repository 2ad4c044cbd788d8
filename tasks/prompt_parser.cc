#include "tasks/prompt_parser.h"

#include <algorithm>
#include <cctype>
#include <map>
#include <optional>
#include <set>

namespace horti::tasks {
namespace {

// --- lexicon ------------------------------------------------------------------------------------

struct CropWord {
  std::string crop;
  bool plural = false;
};

std::optional<CropWord> CropOf(const std::string& w) {
  static const auto* words = new std::map<std::string, CropWord>{
      {"tomato", {"tomato", false}},           {"tomatoes", {"tomato", true}},
      {"bell_pepper", {"bell_pepper", false}}, {"bell_peppers", {"bell_pepper", true}},
      {"pepper", {"bell_pepper", false}},      {"peppers", {"bell_pepper", true}},
      {"capsicum", {"bell_pepper", false}},    {"capsicums", {"bell_pepper", true}},
      {"eggplant", {"eggplant", false}},       {"eggplants", {"eggplant", true}},
      {"aubergine", {"eggplant", false}},      {"aubergines", {"eggplant", true}},
      {"strawberry", {"strawberry", false}},   {"strawberries", {"strawberry", true}},
      {"lettuce", {"lettuce", false}},         {"lettuces", {"lettuce", true}},
  };
  auto it = words->find(w);
  if (it == words->end()) return std::nullopt;
  return it->second;
}

// Part nouns; "cluster" and "flower" are resolved later.
std::optional<std::pair<std::string, bool>> PartOf(const std::string& w) {
  static const auto* words = new std::map<std::string, std::pair<std::string, bool>>{
      {"leaf", {"leaf", false}},
      {"leaves", {"leaf", true}},
      {"foliage", {"leaf", false}},
      {"stem", {"stem", false}},
      {"stems", {"stem", true}},
      {"stalk", {"stem", false}},
      {"stalks", {"stem", true}},
      {"cluster", {"cluster", false}},
      {"clusters", {"cluster", true}},
      {"truss", {"cluster", false}},
      {"trusses", {"cluster", true}},
      {"bunch", {"cluster", false}},
      {"bunches", {"cluster", true}},
      {"fruit", {"fruit", false}},
      {"fruits", {"fruit", true}},
      {"lettuce_head", {"lettuce_head", false}},
      {"lettuce_heads", {"lettuce_head", true}},
      {"head", {"lettuce_head", false}},
      {"heads", {"lettuce_head", true}},
      {"flower", {"flower", false}},
      {"flowers", {"flower", true}},
      {"blossom", {"flower", false}},
      {"blossoms", {"flower", true}},
  };
  auto it = words->find(w);
  if (it == words->end()) return std::nullopt;
  return it->second;
}

bool IsAttribute(const std::string& w) {
  static const auto* words = new std::set<std::string>{"ripe",   "unripe", "red",    "green",
                                                       "yellow", "orange", "purple", "white"};
  return words->count(w) > 0;
}

std::optional<int> NumberOf(const std::string& w) {
  static const auto* words = new std::map<std::string, int>{
      {"a", 1},    {"an", 1},   {"one", 1},     {"single", 1}, {"two", 2}, {"three", 3},
      {"both", 2}, {"pair", 2}, {"another", 1}, {"1", 1},      {"2", 2},   {"3", 3},
      {"four", 4}, {"five", 5}, {"six", 6},     {"4", 4},      {"5", 5},   {"6", 6}};
  auto it = words->find(w);
  if (it == words->end()) return std::nullopt;
  return it->second;
}

std::optional<int> OrdinalOf(const std::string& w) {
  static const auto* words = new std::map<std::string, int>{
      {"first", 0}, {"second", 1}, {"third", 2}, {"1st", 0}, {"2nd", 1}, {"3rd", 2}};
  auto it = words->find(w);
  if (it == words->end()) return std::nullopt;
  return it->second;
}

bool IsPhotoNoun(const std::string& w) {
  static const auto* words = new std::set<std::string>{
      "photo", "photos", "picture", "pictures", "image",    "images",    "view",       "views",
      "shot",  "shots",  "closeup", "closeups", "snapshot", "snapshots", "photographs"};
  return words->count(w) > 0;
}

bool IsPhotoVerb(const std::string& w) {
  static const auto* words = new std::set<std::string>{
      "take", "capture", "photograph", "snap", "shoot", "focus", "record", "image", "inspect"};
  return words->count(w) > 0;
}

bool IsPlantNoun(const std::string& w) { return w == "plant" || w == "plants"; }

// Words that may stand between a determiner and a noun without changing what is meant.
bool IsFiller(const std::string& w) {
  static const auto* words = new std::set<std::string>{
      "different", "detailed", "closeup", "close",  "broad",   "thin",  "thick",   "main",
      "visible",   "clear",    "good",    "nice",   "healthy", "full",  "whole",   "individual",
      "separate",  "distinct", "other",   "new",    "more",    "large", "small",   "big",
      "fresh",     "mature",   "young",   "entire", "fully",   "sharp", "focused", "quick",
      "the",       "a",        "an",      "single", "nearby",  "close", "some",    "its",
      "their",     "tip",      "camera",  "up"};
  return words->count(w) > 0;
}

std::optional<std::string> DirectionOf(const std::string& w) {
  static const auto* words =
      new std::map<std::string, std::string>{{"northernmost", "northernmost"},
                                             {"northern", "northernmost"},
                                             {"north", "northernmost"},
                                             {"southernmost", "southernmost"},
                                             {"southern", "southernmost"},
                                             {"south", "southernmost"},
                                             {"easternmost", "easternmost"},
                                             {"eastern", "easternmost"},
                                             {"east", "easternmost"},
                                             {"westernmost", "westernmost"},
                                             {"western", "westernmost"},
                                             {"west", "westernmost"},
                                             {"middle", "middle"},
                                             {"central", "middle"},
                                             {"center", "middle"},
                                             {"centre", "middle"}};
  auto it = words->find(w);
  if (it == words->end()) return std::nullopt;
  return it->second;
}

// The words of a prompt, and before which of them a sequence word stood ("then", "after that",
// "afterwards", "finally", "lastly", a sentence's first "next"), which the words leave out.
struct Tokens {
  std::vector<std::string> words;
  std::vector<char> sequence_before;  // per word
};

// Stands for a sequence word between Tokenize's passes (no word has a space).
constexpr const char* kSequenceMark = "sequence mark";

bool IsSequenceWord(const std::string& w, const std::string& next, bool sentence_start) {
  return w == "then" || w == "finally" || w == "afterwards" || w == "lastly" ||
         (w == "after" && next == "that") || (w == "next" && sentence_start);
}

Tokens Tokenize(const std::string& prompt) {
  std::string s;
  for (size_t i = 0; i < prompt.size(); ++i) {
    const unsigned char c = static_cast<unsigned char>(prompt[i]);
    // Em and en dashes (UTF-8 E2 80 93/94) introduce a list, like a colon.
    if (c == 0xE2 && i + 2 < prompt.size() && static_cast<unsigned char>(prompt[i + 1]) == 0x80 &&
        (static_cast<unsigned char>(prompt[i + 2]) == 0x93 ||
         static_cast<unsigned char>(prompt[i + 2]) == 0x94)) {
      s += " : ";
      i += 2;
      continue;
    }
    if (std::isalnum(c)) {
      s += static_cast<char>(std::tolower(c));
    } else if (c == ',' || c == ';' || c == ':' || c == '.' || c == '!' || c == '?') {
      s += ' ';
      s += (c == '!' || c == '?') ? '.' : static_cast<char>(c);
      s += ' ';
    } else if (c == '\'') {
      // "plant's" -> "plants" would change the number: drop the possessive.
      if (i + 1 < prompt.size() && prompt[i + 1] == 's') ++i;
    } else {
      s += ' ';
    }
  }
  std::vector<std::string> raw;
  size_t pos = 0;
  while (pos < s.size()) {
    while (pos < s.size() && s[pos] == ' ') ++pos;
    size_t end = pos;
    while (end < s.size() && s[end] != ' ') ++end;
    if (end > pos) raw.push_back(s.substr(pos, end - pos));
    pos = end;
  }
  std::vector<std::string> out;
  for (size_t i = 0; i < raw.size(); ++i) {
    const std::string& w = raw[i];
    const std::string next = i + 1 < raw.size() ? raw[i + 1] : "";
    if (IsSequenceWord(w, next, out.empty() || out.back() == ".")) {
      out.push_back(kSequenceMark);
      if (w == "after") ++i;  // "after that"
      continue;
    }
    if (w == "bell" && (next == "pepper" || next == "peppers")) {
      out.push_back(next == "pepper" ? "bell_pepper" : "bell_peppers");
      ++i;
    } else if (w == "lettuce" && (next == "head" || next == "heads")) {
      out.push_back(next == "head" ? "lettuce_head" : "lettuce_heads");
      ++i;
    } else if ((w == "northern" || w == "southern" || w == "eastern" || w == "western") &&
               next == "most") {
      out.push_back(w + "most");
      ++i;
    } else if (w == "northenmost" || w == "nothernmost") {
      out.push_back("northernmost");
    } else if (w == "close" && (next == "up" || next == "ups")) {
      out.push_back(next == "up" ? "closeup" : "closeups");
      ++i;
    } else if (w == "head" && (next == "to" || next == "over" || next == "toward" ||
                               next == "towards" || next == "for" || next == "back")) {
      continue;  // "head to the tomato plants" is a verb
    } else if (w == "tip" && next == "camera") {
      ++i;  // "the tip camera" names the tool, not a target
    } else if (w == "also" || w == "please") {
      continue;
    } else {
      out.push_back(w);
    }
  }
  Tokens tokens;
  bool sequence = false;
  for (const std::string& w : out) {
    if (w == kSequenceMark) {
      sequence = true;
      continue;
    }
    tokens.words.push_back(w);
    tokens.sequence_before.push_back(sequence ? 1 : 0);
    sequence = false;
  }
  return tokens;
}

// The attribute a target keeps of those named: a colour says more than ripeness ("a ripe yellow
// tomato" is a yellow one).
std::string AttributeOf(const std::vector<std::string>& attributes) {
  std::string attribute;
  for (const auto& a : attributes) {
    if (attribute.empty() || (attribute == "ripe" || attribute == "unripe")) attribute = a;
  }
  return attribute;
}

// --- items
// ----------------------------------------------------------------------------------------

struct PlantItem {
  std::string crop;
  int count = 1;
  PlantSelector selector;
};

struct TargetItem {
  std::string part;  // a PartNames() value, or "plant" for "a photo of a lettuce plant"
  std::string crop;  // crop the target implies ("" for leaf, stem...)
  std::string attribute;
  int count = 1;
  bool count_open = false;  // plural without a number: "photos of leaves"
  int sentence = 0, group = 0;
  std::optional<int> photo_count;  // "three pictures: ..." in force when it was named
  // A reference to the plant it belongs to: ordinal among plants (of `ref_crop` if set).
  bool has_ref = false;
  int ref_ordinal = -1;
  std::string ref_crop;
};

struct EachItem {
  int sentence = 0;
  std::optional<int> photo_count;
  size_t targets_before = 0;  // targets listed before the marker
};

struct Ref {
  int ordinal = -1;  // -1: "the tomato" (the first plant of that crop not referred to yet)
  std::string crop;
};

// One target to photograph (a TargetItem's count expanded) and the plant slot it is bound to.
struct Single {
  size_t item;    // index into the targets
  int slot = -1;  // -1: not bound yet
};

class Parser {
 public:
  explicit Parser(Tokens tokens)
      : t_(std::move(tokens.words)), sequence_before_(std::move(tokens.sequence_before)) {}
  ParsedPrompt Run();

 private:
  const std::string& At(size_t i) const {
    static const std::string kEmpty;
    return i < t_.size() ? t_[i] : kEmpty;
  }
  void Fail(const std::string& why) {
    if (problem_.empty()) problem_ = why;
  }
  // Determiners, numbers and modifiers before a noun ("the two ripe", "another", "the
  // northernmost").
  struct Modifiers {
    std::optional<int> count;
    bool definite = false, another = false;
    std::vector<std::string> attributes;
    std::string superlative;
  };
  // The noun of a phrase: a crop, a part or both ("tomato leaf"), or a crop's plant ("tomato
  // plant", "cluster of lettuce plants").
  struct Head {
    bool crop_word = false;  // the first noun is a crop word ("tomato", not "cluster of tomatoes")
    std::string crop;
    std::string part;  // a PartOf() value, "" for none
    bool plural = false;
    bool plant_noun = false;
  };

  // The scan: reads the tokens left to right into plants, targets and references.
  void Scan();
  // Records a cut in the plants named so far for each sequence word before tokens up to `i`.
  void NoteSequence(size_t i);
  // Whether a phrase orders the whole list of plants: "in turn", "one after another", "one by
  // one", "in this order", "in order" (not "in order to").
  bool ListInOrder() const;
  // Whether the prompt orders the plants, in the sense of Task::ordered: its sequence words cut
  // the plants into groups served one after another, and each group's plants are interchangeable
  // (one crop and selector), so that the listed order says no more than the prompt. A partial
  // order ("a tomato and an eggplant plant, then a pepper plant") is not judged.
  bool OrdersPlants() const;
  bool TryEach(size_t& i);
  bool TryRef(size_t& i);
  bool TrySelector(size_t& i);
  bool TryNounPhrase(size_t& i);
  Modifiers ReadModifiers(size_t& j) const;
  void ReadPhotoNoun(const Modifiers& m, size_t j);
  // "a green and a ripe tomato": records the first target when a crop follows; returns where the
  // scan goes on.
  size_t ReadModifiersWithoutNoun(const Modifiers& m, size_t j);
  // Reads the noun at `j` and what completes it, moving `j` past them; a "cluster of ..." may add
  // attributes.
  Head ReadHead(size_t& j, std::vector<std::string>& attributes) const;
  void ReadClusterOf(Head& h, size_t& j, std::vector<std::string>& attributes) const;
  // Whether the phrase starting at token `i` names a plant to go to rather than a target.
  bool NamesPlant(const Head& h, const Modifiers& m, size_t i) const;
  void AddPlant(const Head& h, const Modifiers& m);
  void AddWholePlantTarget(const Head& h, const Modifiers& m);
  void AddPartTarget(const Head& h, const Modifiers& m);
  void BindPending(const Ref& ref);
  void AddTarget(TargetItem item);

  // After the scan: counts, plant slots and the binding of every target to a slot. Each step that
  // can fail returns why.
  void ShareOpenPhotoCounts();
  void ImplyPlantsFromTargets();
  std::optional<std::string> Annotate(ParsedPrompt& out);
  std::optional<std::string> NamingProblem() const;
  void LayOutSlots();
  std::optional<std::string> CropWithoutPlant() const;
  std::optional<std::string> BindTargets();
  std::optional<std::string> BindReferences();
  void BindGroups();
  void BindEach(const EachItem& e);
  void DistributeInOrder();
  std::optional<std::string> BindSoleCandidates();
  std::optional<std::string> AddInspections(ParsedPrompt& out);
  std::optional<int> ResolveRef(const Ref& ref, std::vector<bool>& referred) const;
  bool Compatible(size_t item, int slot) const;  // the target item's crop fits the slot's plant
  std::vector<size_t> Unbound() const;           // indices into singles_ without a slot
  std::vector<int> SlotsWithoutTargets() const;

  std::vector<std::string> t_;
  std::vector<char> sequence_before_;  // per token: a sequence word stood before it
  size_t sequence_checked_ = 0;        // tokens whose sequence_before_ NoteSequence has read
  std::vector<size_t> cuts_;           // plant items named before each sequence word
  std::string problem_;
  std::vector<PlantItem> plants_;
  std::vector<TargetItem> targets_;
  std::vector<EachItem> each_;
  std::vector<size_t> pending_;  // targets waiting for a post-positioned reference
  std::optional<Ref> pre_ref_;   // "At the first tomato plant, ..." until the sentence ends
  bool photo_region_ = false;
  bool last_was_target_ = false;
  int sentence_ = 0, group_ = 0;
  std::optional<int> photo_count_;
  std::vector<Ref> refs_;  // every reference, to map to plants after the scan
  std::vector<int> target_ref_;
  // Plant slots (each plant item's count expanded, in the prompt's order) and single targets.
  std::vector<NavigationSubgoal> navigation_;
  std::vector<std::string> slot_crop_;
  std::vector<Single> singles_;
};

void Parser::AddTarget(TargetItem item) {
  item.sentence = sentence_;
  item.group = group_;
  item.photo_count = photo_count_;
  targets_.push_back(item);
  target_ref_.push_back(-1);
  last_was_target_ = true;
  if (pre_ref_) {
    refs_.push_back(*pre_ref_);
    target_ref_.back() = static_cast<int>(refs_.size()) - 1;
  } else {
    pending_.push_back(targets_.size() - 1);
  }
}

void Parser::BindPending(const Ref& ref) {
  refs_.push_back(ref);
  for (size_t idx : pending_) target_ref_[idx] = static_cast<int>(refs_.size()) - 1;
  pending_.clear();
}

bool Parser::TryEach(size_t& i) {
  const std::string& w = At(i);
  const bool prep = w == "from" || w == "on" || w == "of" || w == "at" || w == "for" || w == "in";
  size_t j = i;
  if (prep && At(i + 1) == "each") {
    j = i + 2;
  } else if (w == "each" && IsPlantNoun(At(i + 1))) {
    j = i + 1;
  } else if (w == "per" && IsPlantNoun(At(i + 1))) {
    j = i + 2;
  } else {
    return false;
  }
  while (IsPlantNoun(At(j)) || At(j) == "one") ++j;
  if (At(j) == "of" && At(j + 1) == "them") j += 2;
  if (CropOf(At(j)) && IsPlantNoun(At(j + 1))) j += 2;  // "from each tomato plant"
  each_.push_back({sentence_, photo_count_, targets_.size()});
  i = j;
  return true;
}

bool Parser::TryRef(size_t& i) {
  const std::string& w = At(i);
  const bool pre = w == "at";
  if (!(pre || w == "on" || w == "from" || w == "for" || w == "of" || w == "in")) return false;
  if (At(i + 1) != "the") return false;
  size_t j = i + 2;
  Ref ref;
  if (auto ord = OrdinalOf(At(j))) {
    ref.ordinal = *ord;
    ++j;
  } else if (w == "of" || w == "in") {
    return false;  // "of the main stem", "in the middle row" are not references
  }
  if (auto crop = CropOf(At(j)); crop && !crop->plural) {
    ref.crop = crop->crop;
    ++j;
  }
  if (IsPlantNoun(At(j))) ++j;
  if (ref.ordinal < 0 && ref.crop.empty()) return false;
  // "a leaf on the tomato plant in the middle row" is a selector, not a reference: leave "in".
  if (pre) {
    pre_ref_ = ref;
    if (At(j) == ",") ++j;
  } else if ((At(j).empty() || At(j) == ";" || At(j) == ".") &&
             std::all_of(pending_.begin(), pending_.end(), [&](size_t k) {
               return ref.crop.empty() || targets_[k].crop.empty() || targets_[k].crop == ref.crop;
             })) {
    BindPending(ref);  // "a ripe tomato, a leaf, and a stem on the first plant;": the whole group
  } else if (!pending_.empty()) {
    // "a ripe tomato, a leaf on the second tomato, and an eggplant": the target just before.
    const size_t last = pending_.back();
    pending_.pop_back();
    std::vector<size_t> rest = pending_;
    pending_ = {last};
    BindPending(ref);
    pending_ = rest;
  }
  i = j;
  return true;
}

bool Parser::TrySelector(size_t& i) {
  const std::string& w = At(i);
  if (w != "in" && w != "on" && w != "from") return false;
  size_t j = i + 1;
  if (At(j) == "the") ++j;
  PlantSelector sel;
  if (At(j) == "different" || At(j) == "separate" || At(j) == "distinct") {
    if (At(j + 1) != "rows" && At(j + 1) != "row") return false;
    sel.different_row = true;
    j += 2;
  } else if (auto dir = DirectionOf(At(j)); dir && (At(j + 1) == "row" || At(j + 1) == "rows")) {
    sel.row = *dir;
    j += 2;
  } else {
    return false;
  }
  if (plants_.empty()) {
    Fail("a row is named before any plant");
  } else {
    PlantSelector& s = plants_.back().selector;
    if (sel.different_row) s.different_row = true;
    if (!sel.row.empty()) s.row = sel.row;
  }
  i = j;
  return true;
}

Parser::Modifiers Parser::ReadModifiers(size_t& j) const {
  Modifiers m;
  for (;; ++j) {
    const std::string& w = At(j);
    if (w.empty()) break;
    if (w == "the") {
      m.definite = true;
      continue;
    }
    if (auto n = NumberOf(w)) {
      // "another one for leaves", "another of leaves".
      if (w == "another") {
        m.another = true;
        if (At(j + 1) == "one" || At(j + 1) == "for" || At(j + 1) == "of") {
          m.count = 1;
          while (At(j + 1) == "one" || At(j + 1) == "for" || At(j + 1) == "of") ++j;
          continue;
        }
      }
      // "one of a green tomato": the number belongs to the phrase after "of".
      if (At(j + 1) == "of" && At(j + 2) != "them") {
        ++j;
        continue;
      }
      if (!m.count || *m.count == 1) m.count = *n;
      continue;
    }
    if (IsAttribute(w)) {
      m.attributes.push_back(w);
      continue;
    }
    if (auto dir = DirectionOf(w);
        dir && *dir != "middle" && w.size() > 6 && w.substr(w.size() - 4) == "most") {
      m.superlative = *dir;
      continue;
    }
    if (IsFiller(w)) continue;
    break;
  }
  return m;
}

void Parser::ReadPhotoNoun(const Modifiers& m, size_t j) {
  photo_region_ = true;
  if (m.count && (At(j - 1) != "a" || *m.count != 1)) photo_count_ = m.count;
  if (m.count && *m.count == 1) photo_count_ = 1;
}

size_t Parser::ReadModifiersWithoutNoun(const Modifiers& m, size_t j) {
  if (m.attributes.empty() || At(j) != "and") return j;
  size_t k = j + 1;
  while (NumberOf(At(k)) || IsFiller(At(k)) || IsAttribute(At(k))) ++k;
  auto c = CropOf(At(k));
  if (!c) return j;
  TargetItem t;
  t.part = c->crop == "lettuce" ? "lettuce_head" : "fruit";
  t.crop = c->crop;
  t.attribute = m.attributes.front();
  t.count = m.count.value_or(1);
  AddTarget(t);
  return j + 1;
}

Parser::Head Parser::ReadHead(size_t& j, std::vector<std::string>& attributes) const {
  const auto crop = CropOf(At(j));
  const auto part = PartOf(At(j));
  Head h;
  h.crop_word = crop.has_value();
  h.crop = crop ? crop->crop : "";
  h.plural = crop ? crop->plural : part->second;
  h.part = part ? part->first : "";
  ++j;
  // Compound heads: "tomato plant", "tomato leaf", "tomato cluster", "lettuce clusters".
  if (crop && IsPlantNoun(At(j))) {
    h.plant_noun = true;
    h.plural = At(j) == "plants";
    ++j;
  } else if (crop) {
    if (auto p2 = PartOf(At(j))) {
      h.part = p2->first;
      h.plural = p2->second;
      ++j;
    }
  }
  if (h.part == "cluster" && !crop && At(j) == "of") ReadClusterOf(h, j, attributes);
  return h;
}

void Parser::ReadClusterOf(Head& h, size_t& j, std::vector<std::string>& attributes) const {
  // "cluster of strawberries", "clusters of lettuce plants", "cluster of leaves".
  size_t k = j + 1;
  while (IsFiller(At(k)) || IsAttribute(At(k))) {
    if (IsAttribute(At(k))) attributes.push_back(At(k));
    ++k;
  }
  if (auto c = CropOf(At(k))) {
    h.crop = c->crop;
    j = k + 1;
    if (IsPlantNoun(At(j))) {
      h.plant_noun = true;
      ++j;
    }
  } else if (auto p2 = PartOf(At(k)); p2 && p2->first == "leaf") {
    h.part = "leaf";
    j = k + 1;
  }
}

bool Parser::NamesPlant(const Head& h, const Modifiers& m, size_t i) const {
  const bool lettuce_group = h.crop == "lettuce" && (h.part == "cluster" || h.plant_noun);
  // A bare crop names a plant in the navigation part of a prompt ("move to an eggplant, a tomato
  // plant, ..."), unless it carries an attribute or continues a list of targets.
  const bool in_target_list =
      !targets_.empty() && (At(i - 1) == "," || At(i - 1) == "and") && last_was_target_;
  const bool bare_crop_plant =
      h.crop_word && h.part.empty() && !photo_region_ && m.attributes.empty() && !in_target_list;
  return h.plant_noun || bare_crop_plant || (lettuce_group && !photo_region_);
}

void Parser::AddPlant(const Head& h, const Modifiers& m) {
  PlantItem p;
  p.crop = h.crop;
  p.count = (m.definite && h.plural && !m.count) ? 1 : m.count.value_or(1);
  p.selector.plant = m.superlative;
  if (m.another) p.count = 1;
  plants_.push_back(p);
  last_was_target_ = false;
}

void Parser::AddWholePlantTarget(const Head& h, const Modifiers& m) {
  TargetItem t;
  t.part = "plant";
  t.crop = h.crop;
  t.count = m.count ? *m.count : (h.plural ? photo_count_.value_or(1) : 1);
  AddTarget(t);
}

void Parser::AddPartTarget(const Head& h, const Modifiers& m) {
  TargetItem t;
  t.crop = h.crop;
  t.attribute = AttributeOf(m.attributes);
  if (h.part.empty()) {
    t.part = h.crop == "lettuce" ? "lettuce_head" : "fruit";
  } else if (h.part == "cluster") {
    t.part = h.crop == "lettuce" ? "lettuce_head" : "fruit_cluster";
  } else {
    t.part = h.part;
  }
  if (t.part == "lettuce_head") t.crop = "lettuce";
  if (t.part == "flower") {
    Fail("flowers are not a part the judge scores");
  }
  if (m.count) {
    t.count = *m.count;
  } else if (h.plural) {
    t.count_open = true;
  }
  AddTarget(t);
}

bool Parser::TryNounPhrase(size_t& i) {
  size_t j = i;
  Modifiers m = ReadModifiers(j);
  // "two of them": heads on the plant just named ("the lettuce plants ... two of them").
  if (m.count && At(j) == "of" && At(j + 1) == "them") {
    TargetItem t;
    t.part = "plant";
    t.crop = plants_.empty() ? "" : plants_.back().crop;
    t.count = *m.count;
    AddTarget(t);
    i = j + 2;
    return true;
  }
  if (IsPhotoNoun(At(j))) {
    ReadPhotoNoun(m, j);
    i = j + 1;
    // "photos of ...": a following plural without a number takes the photo count.
    if (At(i) == "of") ++i;
    return true;
  }
  if (!CropOf(At(j)) && !PartOf(At(j))) {
    if (j == i) return false;
    // Modifiers without a noun: "a green and a ripe tomato" -> the noun comes later.
    i = ReadModifiersWithoutNoun(m, j);
    return true;
  }
  const Head h = ReadHead(j, m.attributes);
  if (At(j) == "junction" || At(j) == "junctions") {
    i = j + 1;  // "a stem at a leaf junction": the leaf only says where
    return true;
  }
  const bool after_photo_of = At(i - 1) == "of" && i >= 2 && IsPhotoNoun(At(i - 2));
  if (!NamesPlant(h, m, i)) {
    AddPartTarget(h, m);
  } else if (after_photo_of) {
    AddWholePlantTarget(h, m);  // "a photo of a lettuce plant", "views of different lettuce plants"
  } else {
    AddPlant(h, m);
  }
  i = j;
  return true;
}

void Parser::NoteSequence(size_t i) {
  for (; sequence_checked_ <= i && sequence_checked_ < t_.size(); ++sequence_checked_) {
    if (sequence_before_[sequence_checked_]) cuts_.push_back(plants_.size());
  }
}

bool Parser::ListInOrder() const {
  for (size_t i = 0; i < t_.size(); ++i) {
    const std::string& w = t_[i];
    if (w == "in" && At(i + 1) == "turn") return true;
    if (w == "one" && At(i + 1) == "after" && (At(i + 2) == "another" || At(i + 2) == "the")) {
      return true;
    }
    if (w == "one" && At(i + 1) == "by" && At(i + 2) == "one") return true;
    if (w == "in" && (At(i + 1) == "this" || At(i + 1) == "that") && At(i + 2) == "order") {
      return true;
    }
    if (w == "in" && At(i + 1) == "order" && At(i + 2) != "to") return true;
  }
  return false;
}

bool Parser::OrdersPlants() const {
  if (slot_crop_.size() < 2) return false;
  if (ListInOrder()) return true;
  std::set<size_t> cuts;
  for (size_t c : cuts_) {
    if (c > 0 && c < plants_.size()) cuts.insert(c);
  }
  if (cuts.empty()) return false;
  auto same = [](const PlantItem& a, const PlantItem& b) {
    return a.crop == b.crop && a.selector.row == b.selector.row &&
           a.selector.plant == b.selector.plant &&
           a.selector.different_row == b.selector.different_row;
  };
  size_t group_start = 0;
  for (size_t k = 1; k < plants_.size(); ++k) {
    if (cuts.count(k)) {
      group_start = k;
    } else if (!same(plants_[k], plants_[group_start])) {
      return false;
    }
  }
  return true;
}

void Parser::Scan() {
  for (size_t i = 0; i < t_.size();) {
    NoteSequence(i);
    const std::string& w = t_[i];
    if (w == ".") {
      ++sentence_;
      ++group_;
      pre_ref_.reset();
      pending_.clear();
      photo_count_.reset();
      ++i;
      continue;
    }
    if (w == ";") {
      ++group_;
      pending_.clear();
      ++i;
      continue;
    }
    if (w == ":") {
      pending_.clear();
      ++i;
      continue;
    }
    if (IsPhotoVerb(w)) photo_region_ = true;
    if (TryEach(i) || TryRef(i) || TrySelector(i) || TryNounPhrase(i)) continue;
    ++i;
  }
}

std::optional<int> Parser::ResolveRef(const Ref& ref, std::vector<bool>& referred) const {
  // Plant slots in order; `referred` marks the slots a crop-only reference has used.
  std::vector<int> slots;
  int slot = 0;
  for (const auto& p : plants_) {
    for (int k = 0; k < p.count; ++k, ++slot) {
      if (ref.crop.empty() || p.crop == ref.crop) slots.push_back(slot);
    }
  }
  if (ref.ordinal >= 0) {
    if (ref.ordinal >= static_cast<int>(slots.size())) return std::nullopt;
    return slots[ref.ordinal];
  }
  for (int s : slots) {
    if (!referred[s]) {
      referred[s] = true;
      return s;
    }
  }
  return slots.empty() ? std::nullopt : std::optional<int>(slots.front());
}

void Parser::ShareOpenPhotoCounts() {
  for (auto& t : targets_) {
    if (!t.count_open) continue;
    t.count = 1;
    if (!t.photo_count) continue;
    int named = 0, open = 0;
    for (const auto& o : targets_) {
      if (o.sentence != t.sentence) continue;
      if (o.count_open) {
        ++open;
      } else {
        named += o.count;
      }
    }
    if (open == 1 && *t.photo_count > named) t.count = *t.photo_count - named;
  }
}

void Parser::ImplyPlantsFromTargets() {
  for (const auto& t : targets_) {
    if (t.crop.empty()) continue;
    const bool known = std::any_of(plants_.begin(), plants_.end(),
                                   [&](const PlantItem& p) { return p.crop == t.crop; });
    if (!known) plants_.push_back({t.crop, 1, {}});
  }
}

std::optional<std::string> Parser::NamingProblem() const {
  if (!problem_.empty()) return problem_;
  if (plants_.empty()) {
    return targets_.empty() ? "names neither a plant nor a target"
                            : "names no plant and no target implies one";
  }
  if (targets_.empty()) return "names no target to photograph";
  return std::nullopt;
}

void Parser::LayOutSlots() {
  for (const auto& p : plants_) {
    for (int k = 0; k < p.count; ++k) {
      navigation_.push_back({p.crop, p.selector});
      slot_crop_.push_back(p.crop);
    }
  }
}

std::optional<std::string> Parser::CropWithoutPlant() const {
  for (const auto& t : targets_) {
    if (!t.crop.empty() &&
        std::find(slot_crop_.begin(), slot_crop_.end(), t.crop) == slot_crop_.end()) {
      return "asks for a " + t.crop + " target but names no " + t.crop + " plant";
    }
  }
  return std::nullopt;
}

bool Parser::Compatible(size_t item, int slot) const {
  const TargetItem& t = targets_[item];
  return t.crop.empty() || t.crop == slot_crop_[slot];
}

std::vector<size_t> Parser::Unbound() const {
  std::vector<size_t> idx;
  for (size_t k = 0; k < singles_.size(); ++k) {
    if (singles_[k].slot < 0) idx.push_back(k);
  }
  return idx;
}

std::vector<int> Parser::SlotsWithoutTargets() const {
  std::vector<int> free;
  for (int s = 0; s < static_cast<int>(slot_crop_.size()); ++s) {
    const bool used =
        std::any_of(singles_.begin(), singles_.end(), [&](const Single& x) { return x.slot == s; });
    if (!used) free.push_back(s);
  }
  return free;
}

std::optional<std::string> Parser::BindReferences() {
  std::vector<bool> referred(slot_crop_.size(), false);
  std::map<int, int> ref_slot;
  for (auto& s : singles_) {
    const int r = target_ref_[s.item];
    if (r < 0) continue;
    if (!ref_slot.count(r)) {
      auto slot = ResolveRef(refs_[r], referred);
      if (!slot) return "refers to a plant that was not named";
      ref_slot[r] = *slot;
    }
    s.slot = ref_slot[r];
  }
  return std::nullopt;
}

void Parser::BindGroups() {
  const int n_slots = static_cast<int>(slot_crop_.size());
  std::vector<int> groups;
  for (size_t k : Unbound()) {
    const int g = targets_[singles_[k].item].group;
    if (std::find(groups.begin(), groups.end(), g) == groups.end()) groups.push_back(g);
  }
  if (groups.size() < 2 || static_cast<int>(groups.size()) != n_slots ||
      static_cast<int>(SlotsWithoutTargets().size()) != n_slots) {
    return;
  }
  for (size_t k : Unbound()) {
    const int g = targets_[singles_[k].item].group;
    singles_[k].slot =
        static_cast<int>(std::find(groups.begin(), groups.end(), g) - groups.begin());
  }
}

void Parser::BindEach(const EachItem& e) {
  const int n_slots = static_cast<int>(slot_crop_.size());
  std::vector<size_t> scope;
  for (size_t k : Unbound()) {
    if (targets_[singles_[k].item].sentence == e.sentence) scope.push_back(k);
  }
  if (scope.empty()) return;
  const bool one_each = e.photo_count.value_or(0) == 1 ||
                        (!e.photo_count && static_cast<int>(scope.size()) == n_slots &&
                         n_slots > 1 && scope.size() > 1);
  if (one_each && static_cast<int>(scope.size()) == n_slots) return;  // distributed later
  std::vector<Single> added;
  for (size_t k : scope) {
    bool first = true;
    for (int s = 0; s < n_slots; ++s) {
      if (!Compatible(singles_[k].item, s)) continue;
      if (first) {
        singles_[k].slot = s;
        first = false;
      } else {
        added.push_back({singles_[k].item, s});
      }
    }
  }
  singles_.insert(singles_.end(), added.begin(), added.end());
}

void Parser::DistributeInOrder() {
  const std::vector<size_t> rest = Unbound();
  for (size_t r = 0; r < rest.size(); ++r) {
    Single& single = singles_[rest[r]];
    const std::vector<int> free = SlotsWithoutTargets();
    std::map<std::string, int> demand;  // later targets bound to a crop
    for (size_t q = r + 1; q < rest.size(); ++q) {
      const std::string& c = targets_[singles_[rest[q]].item].crop;
      if (!c.empty()) ++demand[c];
    }
    for (int s : free) {
      if (!Compatible(single.item, s)) continue;
      if (targets_[single.item].crop.empty()) {
        int supply = 0;
        for (int f : free) supply += slot_crop_[f] == slot_crop_[s] ? 1 : 0;
        if (demand.count(slot_crop_[s]) && supply <= demand[slot_crop_[s]]) continue;
      }
      single.slot = s;
      break;
    }
  }
}

std::optional<std::string> Parser::BindSoleCandidates() {
  for (size_t k : Unbound()) {
    const TargetItem& t = targets_[singles_[k].item];
    int candidate = -1, candidates = 0;
    for (int s = 0; s < static_cast<int>(slot_crop_.size()); ++s) {
      if (Compatible(singles_[k].item, s)) {
        candidate = s;
        ++candidates;
      }
    }
    if (candidates != 1) {
      return "cannot tell which plant the " + t.part +
             (t.attribute.empty() ? "" : " (" + t.attribute + ")") + " belongs to";
    }
    singles_[k].slot = candidate;
  }
  return std::nullopt;
}

std::optional<std::string> Parser::BindTargets() {
  for (size_t k = 0; k < targets_.size(); ++k) {
    for (int c = 0; c < targets_[k].count; ++c) singles_.push_back({k});
  }
  if (auto why = CropWithoutPlant()) return why;
  // 1. Explicit references.
  if (auto why = BindReferences()) return why;
  // 2. Groups separated by semicolons, one per plant.
  BindGroups();
  // 3. "from each": the targets of that sentence go to every plant, unless one photo per plant
  // is asked and there are as many targets as plants.
  for (const EachItem& e : each_) BindEach(e);
  // 4. Distribute what is left, in the prompt's order, one target per plant without a target: a
  // target that implies a crop takes the first such plant of that crop; the others take the first
  // plant whose crop no later crop-bound target still needs.
  DistributeInOrder();
  // 5. What is still unbound fits only one plant, or the prompt leaves it open.
  if (auto why = BindSoleCandidates()) return why;
  if (const std::vector<int> free = SlotsWithoutTargets(); !free.empty()) {
    return "plant " + std::to_string(free.front() + 1) + " has no target to photograph";
  }
  return std::nullopt;
}

std::optional<std::string> Parser::AddInspections(ParsedPrompt& out) {
  std::stable_sort(singles_.begin(), singles_.end(),
                   [](const Single& a, const Single& b) { return a.slot < b.slot; });
  for (const Single& s : singles_) {
    const TargetItem& t = targets_[s.item];
    const std::string& crop = slot_crop_[s.slot];
    if (!Compatible(s.item, s.slot)) {
      return "a " + t.crop + " target is assigned to a " + crop + " plant";
    }
    InspectionSubgoal insp;
    insp.navigation = s.slot;
    insp.attribute = t.attribute;
    insp.part = t.part;
    if (t.part == "plant") {
      if (crop != "lettuce") return "a photo of a whole " + crop + " plant names no part";
      insp.part = "lettuce_head";
    }
    if (insp.part == "lettuce_head" && crop != "lettuce") {
      return "a lettuce head is asked on a " + crop + " plant";
    }
    out.inspection.push_back(insp);
  }
  return std::nullopt;
}

std::optional<std::string> Parser::Annotate(ParsedPrompt& out) {
  if (auto why = NamingProblem()) return why;
  LayOutSlots();
  if (slot_crop_.size() > 3) {
    return "names " + std::to_string(slot_crop_.size()) + " plants (at most 3 are supported)";
  }
  if (auto why = BindTargets()) return why;
  if (auto why = AddInspections(out)) return why;
  out.navigation = navigation_;
  out.ordered = OrdersPlants();
  out.annotated = true;
  Task probe;
  probe.navigation = out.navigation;
  probe.inspection = out.inspection;
  out.category = CategoryOf(probe);
  return std::nullopt;
}

ParsedPrompt Parser::Run() {
  Scan();
  // Plural targets without a number share what is left of the photo count ("three pictures: two
  // strawberry clusters and leaves").
  ShareOpenPhotoCounts();
  // Plants: named, or implied by the targets ("focus the camera on a strawberry").
  if (plants_.empty()) ImplyPlantsFromTargets();
  ParsedPrompt out;
  if (auto why = Annotate(out)) out.problem = *why;
  return out;
}

}  // namespace

ParsedPrompt ParsePrompt(const std::string& prompt) { return Parser(Tokenize(prompt)).Run(); }

}  // namespace horti::tasks
