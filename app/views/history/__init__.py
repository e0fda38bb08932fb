"""The History view: every recorded log and event of the review log, filtered, rated and exported."""
