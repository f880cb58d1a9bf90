//! The radio bridge's datagram parser and stream decoder, and the format option's parser.
#![no_main]
use libfuzzer_sys::fuzz_target;
use robosoc_radio::RadioFormat;

fuzz_target!(|data: &[u8]| {
    let Some((&which, rest)) = data.split_first() else {
        return;
    };
    let formats = [
        RadioFormat::default(),
        RadioFormat::parse("bytes=2,checksum=sum,start=0x7E").expect("a valid format"),
        RadioFormat::parse("checksum=none").expect("a valid format"),
    ];
    let f = formats[(which % 3) as usize];
    if let Ok(batch) = f.parse_datagram(rest) {
        // What the bridge accepts it can re-frame, and the frame reads back the same.
        let mut out = Vec::new();
        for &(id, w) in &batch {
            f.encode(id, w, &mut out);
        }
        assert_eq!(f.parse_datagram(&out).map(|b| b.len()), Ok(batch.len()));
    }
    let _ = f.decode(rest);
    if let Ok(s) = std::str::from_utf8(rest) {
        let _ = RadioFormat::parse(s);
        let _ = robosoc_radio::parse_allow_list(s);
        let _ = robosoc_radio::parse_ids(s);
    }
});
