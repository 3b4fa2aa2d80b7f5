import java.io.File;
import java.util.ArrayList;
import java.util.List;
import java.util.Map;
import java.util.Set;
import java.util.regex.Pattern;
import java.util.stream.Collectors;

import org.semanticweb.owlapi.formats.OWLXMLDocumentFormat;
import org.semanticweb.owlapi.formats.PrefixDocumentFormat;
import org.semanticweb.owlapi.formats.RDFXMLDocumentFormat;
import org.semanticweb.owlapi.model.IRI;
import org.semanticweb.owlapi.model.OWLAnnotation;
import org.semanticweb.owlapi.model.OWLDocumentFormat;
import org.semanticweb.owlapi.model.OWLOntology;
import org.semanticweb.owlapi.model.OWLOntologyCreationException;
import org.semanticweb.owlapi.model.OWLRuntimeException;

/**
 * Protégé round trip with the OWL API (the library Protégé uses), offline.
 *
 * <p>Usage: {@code java RoundTrip CATALOG OUTDIR FILE...}. Each FILE is loaded with its imports
 * resolved only through the Protégé catalog (as Protégé does with {@code catalog-v001.xml}; an
 * unmapped import is an error, never a download), saved as RDF/XML ({@code OUTDIR/NAME.owl}) and
 * OWL/XML ({@code OUTDIR/NAME.owx}), and each saved file is loaded again in a fresh manager.
 *
 * <p>Prints one line per file and format:
 * {@code FILE FORMAT axioms=N logical=L reloaded=N2 logical=L2 same-axioms=B same-annotations=B};
 * counts are of the ontology's own axioms (imports excluded); same-axioms compares the axioms
 * themselves, up to renaming of anonymous individuals. Exit status: 0 all equal,
 * 1 a difference, 2 a file or import could not be loaded, 64 bad usage.
 */
public final class RoundTrip {

    private static final Pattern ANONYMOUS = Pattern.compile("_:genid[0-9]+");

    private RoundTrip() {}

    public static void main(String[] args) throws Exception {
        if (args.length < 3) {
            System.err.println("usage: java RoundTrip CATALOG OUTDIR FILE...");
            System.exit(64);
        }
        Map<IRI, IRI> mapping = DLProfileCheck.readCatalog(new File(args[0]));
        File outdir = new File(args[1]);
        if (!outdir.isDirectory() && !outdir.mkdirs()) {
            System.err.println("cannot create " + outdir);
            System.exit(2);
        }
        boolean allEqual = true;
        for (int i = 2; i < args.length; i++) {
            File file = new File(args[i]);
            String stem = file.getName().replaceFirst("\\.[^.]*$", "");
            try {
                OWLOntology original = DLProfileCheck.load(file, mapping);
                OWLDocumentFormat[] formats = {new RDFXMLDocumentFormat(), new OWLXMLDocumentFormat()};
                String[] suffixes = {".owl", ".owx"};
                for (int k = 0; k < formats.length; k++) {
                    OWLDocumentFormat format = formats[k];
                    OWLDocumentFormat source = original.getOWLOntologyManager().getOntologyFormat(original);
                    if (format instanceof PrefixDocumentFormat && source instanceof PrefixDocumentFormat) {
                        ((PrefixDocumentFormat) format).copyPrefixesFrom((PrefixDocumentFormat) source);
                    }
                    File saved = new File(outdir, stem + suffixes[k]);
                    original.getOWLOntologyManager().saveOntology(original, format, IRI.create(saved.toURI()));
                    OWLOntology reloaded = DLProfileCheck.load(saved, mapping);
                    boolean sameAxioms = canonical(original).equals(canonical(reloaded));
                    boolean sameAnnotations = annotations(original).equals(annotations(reloaded));
                    boolean equal = sameAxioms && sameAnnotations
                            && original.getAxiomCount() == reloaded.getAxiomCount()
                            && original.getLogicalAxiomCount() == reloaded.getLogicalAxiomCount();
                    allEqual &= equal;
                    System.out.println(file + " " + format.getKey().replace(' ', '_')
                            + " axioms=" + original.getAxiomCount()
                            + " logical=" + original.getLogicalAxiomCount()
                            + " reloaded=" + reloaded.getAxiomCount()
                            + " logical=" + reloaded.getLogicalAxiomCount()
                            + " same-axioms=" + sameAxioms
                            + " same-annotations=" + sameAnnotations);
                    if (!sameAxioms) {
                        printDifference("lost", canonical(original), canonical(reloaded));
                        printDifference("gained", canonical(reloaded), canonical(original));
                    }
                }
            } catch (OWLOntologyCreationException | OWLRuntimeException e) {
                String message = e.getMessage() == null ? e.toString() : e.getMessage().trim();
                int newline = message.indexOf('\n');
                System.out.println(file + ": cannot load: "
                        + (newline < 0 ? message : message.substring(0, newline)));
                System.exit(2);
            }
        }
        System.exit(allEqual ? 0 : 1);
    }

    /** Up to five axioms of {@code a} that are not in {@code b}, one per line. */
    private static void printDifference(String what, List<String> a, List<String> b) {
        List<String> rest = new ArrayList<>(b);
        a.stream().filter(x -> !rest.remove(x)).limit(5)
                .forEach(x -> System.out.println("  " + what + ": " + x));
    }

    /**
     * The ontology's axioms as a sorted multiset of their functional-syntax strings, with the
     * labels of anonymous individuals (blank nodes, e.g. the nodes of interaction definitions)
     * blanked: RDF/XML gives them fresh labels on every load, so axioms are compared up to that
     * renaming (OWL/XML keeps the labels).
     */
    private static List<String> canonical(OWLOntology ontology) {
        return ontology.axioms()
                .map(a -> ANONYMOUS.matcher(a.toString()).replaceAll("_:anonymous"))
                .sorted()
                .collect(Collectors.toList());
    }

    private static Set<OWLAnnotation> annotations(OWLOntology ontology) {
        return ontology.annotations().collect(Collectors.toSet());
    }
}
